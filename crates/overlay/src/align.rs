//! Alignment of oblique contours: which contours of two neighbouring slices belong together,
//! and the translation of the upper slice that makes each such group overlap.
//!
//! The overlay connects a contour to the next slice's only where the two overlap. A thin
//! structure that crosses the slices at an angle shifts by a good part of its width from one
//! slice to the next, so the plain overlay makes a twisted band of crescents, or nothing at all
//! where the two do not overlap. Here each *group* of contours that belong together is given a
//! translation `t` of the upper slice (an exact grid vector): the group is overlaid with the
//! upper contours moved by `−t` (the *aligned frame*), and lift maps the layer back by the shear
//! `p ↦ p + h·t` (h = 0 on the lower slice, 1 on the upper one), so both slices' contours end up
//! exactly where they are and every invariant of the layer holds in the aligned frame.
//!
//! **Groups.** Nodes are the polygons of each slice (an outer ring with its holes). Two polygons
//! of different slices are linked when the plain overlay joins them (a region or wall bounded by
//! both), or when the caller forces the connection. A polygon left without partner is then linked
//! by proximity, when the match is unambiguous: first to an unmatched polygon of the other slice
//! that is its nearest unmatched one and has it as its own (a tube that moved off its contour),
//! then, if still alone, to its nearest polygon of the other slice whether matched or not (a
//! branch leaving its trunk). Nearest is by centroid; unambiguous means the second-nearest
//! candidate is at least [`AlignOptions::match_ratio`] times as far, and the distance is at most
//! [`AlignOptions::match_radii`] equivalent radii (√(area/π)) of the larger polygon and
//! [`AlignOptions::match_spacings`] slice spacings (a tube tilted up to about 80°). A group is a
//! connected component.
//!
//! **Shifts.** A group's translation is the difference of its upper and lower area-weighted
//! centroids, rounded to the grid; it is dropped (zero) when shorter than
//! [`AlignOptions::min_shift`] equivalent radii, or when one side of the group holds the other
//! (the plain overlay has falling or rising regions but not both: a nested outline, as at every
//! level of a terrain), so that contours that already overlap well are overlaid exactly as
//! without alignment. Groups that keep no shift form one part together.
//!
//! **Parts must not meet.** Two parts with different translations move relative to each other
//! through the layer. Part `i` lies, at height h, inside `H_i + h·t_i` with `H_i` the convex hull
//! of its lower contours and its moved upper contours; two parts can meet only if `H_i` meets
//! the hull of `H_j` and `H_j + (t_j − t_i)`. That test is exact (orientations of grid points);
//! parts that fail it are merged into one with a common translation, until no two parts can
//! meet. The count of merges is reported.

use strata_core::{
    BoundaryVertex, ContourPoint, DVec2, Grid, LayerOverlay, MovedVertex, NormalisedSlice,
    SegmentRef, SplitPoint, orient2d,
};

use crate::{OverlayError, OverlayOptions, overlay_layer};

/// Policy of the alignment of oblique contours.
#[derive(Debug, Clone, PartialEq)]
pub struct AlignOptions {
    /// Align at all (`false` overlays every layer as it is).
    pub enabled: bool,
    /// A group is aligned only when its centroids lie at least this many equivalent radii
    /// (√(area/π) of its smaller side) apart; below that the plain overlay is kept.
    pub min_shift: f64,
    /// An unmatched polygon is matched by proximity only within this many equivalent radii of
    /// the larger of the two.
    pub match_radii: f64,
    /// … and within this many slice spacings (tan 80° ≈ 5.7: a tube tilted up to about 80°).
    pub match_spacings: f64,
    /// … and only when the second-nearest candidate of either is at least this many times as far.
    pub match_ratio: f64,
    /// In the aligned frame, an upper vertex within this fraction of its (or the lower
    /// vertex's) shortest edge of a lower vertex is held on that vertex, so that contours the
    /// shift makes nearly coincide share their points exactly and become a wall instead of
    /// slivers. Its mesh vertex keeps its own position: the surface deviates from the exact
    /// shear by at most this fraction of the local edge length. Half an edge: contours the
    /// shift brings within half an edge of each other share their points, which is where the
    /// needles between nearly coinciding contours went; the caller lets go of a hold that
    /// turns a triangle over or makes two meet (see [`Holds`]).
    pub snap_fraction: f64,
}

/// Which upper vertices of a layer an aligned part may hold on lower vertices (see
/// [`AlignOptions::snap_fraction`]): a hold moves the vertex in the aligned frame, and the
/// caller, which sees the lifted surface, lets go of those whose move broke it.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum Holds {
    /// Every vertex within reach.
    #[default]
    All,
    /// Every vertex within reach but these, as (ring, vertex) of the full upper slice, sorted.
    AllBut(Vec<[u32; 2]>),
    /// None: every upper vertex lies where the shift puts it.
    Nothing,
}

impl Default for AlignOptions {
    fn default() -> Self {
        AlignOptions {
            enabled: true,
            min_shift: 0.2,
            match_radii: 8.0,
            match_spacings: 6.0,
            match_ratio: 1.5,
            snap_fraction: 0.5,
        }
    }
}

/// Contours of one layer overlaid together, in one frame.
#[derive(Debug, Clone, PartialEq)]
pub struct LayerPart {
    /// Rings of the lower slice in this part (indices into its rings), sorted.
    pub lower_rings: Vec<u32>,
    /// Rings of the upper slice in this part, sorted.
    pub upper_rings: Vec<u32>,
    /// The translation of the upper slice: the part is overlaid with its upper rings moved by
    /// `−shift`. An exact multiple of the grid step in each coordinate.
    pub shift: DVec2,
}

/// How one layer is overlaid.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct AlignmentPlan {
    /// The parts; empty when the layer is overlaid as it is (no group was shifted).
    pub parts: Vec<LayerPart>,
    /// Polygons linked by proximity: (lower outer ring, upper outer ring).
    pub matched: Vec<[u32; 2]>,
    /// How many times two parts that could meet were merged into one with a common shift.
    pub merged: usize,
    /// Groups whose shift was dropped because a moved contour would leave the grid's range.
    pub out_of_range: usize,
    /// Connections the caller forced.
    pub forced: usize,
    /// Forbidden pairs that overlap, so that the overlay joins them anyway.
    pub forbidden_but_overlapping: usize,
}

impl AlignmentPlan {
    /// True when the layer is overlaid as it is.
    pub fn is_plain(&self) -> bool {
        self.parts.is_empty()
    }
}

/// One polygon of a slice: its rings, area and centroid.
#[derive(Debug, Clone)]
struct Polygon {
    rings: Vec<u32>,
    area: f64,
    centroid: DVec2,
}

impl Polygon {
    fn radius(&self) -> f64 {
        (self.area.max(0.0) / std::f64::consts::PI).sqrt()
    }
}

/// Exact even-odd crossing test of `p` against `ring`: `Some(true)` inside, `Some(false)`
/// outside, `None` on the ring.
fn ring_contains(ring: &[DVec2], p: DVec2) -> Option<bool> {
    let mut inside = false;
    for i in 0..ring.len() {
        let (a, b) = (ring[i], ring[(i + 1) % ring.len()]);
        let o = orient2d(a, b, p);
        if o == 0.0
            && p.x >= a.x.min(b.x)
            && p.x <= a.x.max(b.x)
            && p.y >= a.y.min(b.y)
            && p.y <= a.y.max(b.y)
        {
            return None;
        }
        if (a.y > p.y) != (b.y > p.y) && ((b.y > a.y) == (o > 0.0)) {
            inside = !inside;
        }
    }
    Some(inside)
}

/// The polygons of a normalised slice: each counter-clockwise ring with the clockwise rings it
/// is the innermost counter-clockwise container of.
fn polygons(slice: &NormalisedSlice) -> (Vec<Polygon>, Vec<usize>) {
    let areas: Vec<f64> = slice
        .rings
        .iter()
        .map(|r| strata_core::signed_area2(r) / 2.0)
        .collect();
    let outers: Vec<usize> = (0..slice.rings.len()).filter(|&r| areas[r] > 0.0).collect();
    let mut owner = vec![usize::MAX; slice.rings.len()];
    let mut polygons: Vec<Polygon> = Vec::with_capacity(outers.len());
    for (p, &r) in outers.iter().enumerate() {
        owner[r] = p;
        polygons.push(Polygon {
            rings: vec![r as u32],
            area: 0.0,
            centroid: DVec2::ZERO,
        });
    }
    for (r, ring) in slice.rings.iter().enumerate() {
        if areas[r] > 0.0 {
            continue;
        }
        // The innermost counter-clockwise ring that holds the hole: test its vertices until one
        // lies off every candidate's boundary.
        let mut best: Option<usize> = None;
        for &o in &outers {
            let holds = ring
                .iter()
                .find_map(|&v| ring_contains(&slice.rings[o], v))
                .unwrap_or(false);
            if holds && best.is_none_or(|b| areas[o] < areas[b]) {
                best = Some(o);
            }
        }
        if let Some(o) = best {
            owner[r] = owner[o];
            polygons[owner[o]].rings.push(r as u32);
        }
    }
    for polygon in &mut polygons {
        let (mut area, mut moment) = (0.0, DVec2::ZERO);
        for &r in &polygon.rings {
            let ring = &slice.rings[r as usize];
            let base = ring[0];
            for i in 1..ring.len().saturating_sub(1) {
                let (a, b) = (ring[i] - base, ring[i + 1] - base);
                let w = a.perp_dot(b) / 2.0;
                area += w;
                moment += w * (base + (a + b) / 3.0);
            }
        }
        polygon.area = area;
        polygon.centroid = if area > 0.0 {
            moment / area
        } else {
            slice.rings[polygon.rings[0] as usize][0]
        };
        polygon.rings.sort_unstable();
    }
    (polygons, owner)
}

/// Union-find over the polygons of both slices (lower ones first).
struct Groups(Vec<usize>);

impl Groups {
    fn find(&mut self, mut a: usize) -> usize {
        while self.0[a] != a {
            self.0[a] = self.0[self.0[a]];
            a = self.0[a];
        }
        a
    }

    fn join(&mut self, a: usize, b: usize) {
        let (a, b) = (self.find(a), self.find(b));
        if a != b {
            self.0[a.max(b)] = a.min(b);
        }
    }
}

/// Plans how layer `lower`–`upper` is overlaid, from its plain overlay `plain` (computed with
/// the same split points, or none). `forced` lists (lower ring, upper ring) pairs that must be
/// connected, `forbidden` pairs that proximity matching must not connect (a pair the plain
/// overlay joins because the two overlap stays joined: the plan counts it).
pub fn plan_alignment(
    lower: &NormalisedSlice,
    upper: &NormalisedSlice,
    plain: &LayerOverlay,
    grid: &Grid,
    [forced, forbidden]: [&[[u32; 2]]; 2],
    options: &AlignOptions,
) -> AlignmentPlan {
    let mut plan = AlignmentPlan::default();
    if !options.enabled || lower.rings.is_empty() || upper.rings.is_empty() {
        return plan;
    }
    let spacing = upper.z - lower.z;
    let (lower_polygons, lower_owner) = polygons(lower);
    let (upper_polygons, upper_owner) = polygons(upper);
    let n_lower = lower_polygons.len();
    let mut groups = Groups((0..n_lower + upper_polygons.len()).collect());
    let mut linked = vec![false; n_lower + upper_polygons.len()];
    let mut link = |groups: &mut Groups, l: usize, u: usize| {
        if l < lower_owner.len()
            && u < upper_owner.len()
            && lower_owner[l] != usize::MAX
            && upper_owner[u] != usize::MAX
        {
            let (a, b) = (lower_owner[l], n_lower + upper_owner[u]);
            groups.join(a, b);
            linked[a] = true;
            linked[b] = true;
        }
    };
    for region in plain.falling.iter().chain(&plain.rising) {
        let mut rings = [Vec::new(), Vec::new()];
        for ring in region.rings() {
            for edge in &ring.edges {
                let side = match edge.colour {
                    strata_core::Colour::Blue => 0,
                    strata_core::Colour::Red => 1,
                };
                rings[side].push(edge.segment.ring as usize);
            }
        }
        for r in &mut rings {
            r.sort_unstable();
            r.dedup();
        }
        for &l in &rings[0] {
            for &u in &rings[1] {
                link(&mut groups, l, u);
            }
        }
    }
    for wall in &plain.walls {
        link(
            &mut groups,
            wall.lower.ring as usize,
            wall.upper.ring as usize,
        );
    }
    // Each region of the plain overlay, by a polygon it bounds (its node) and its area, to tell
    // a group whose one side holds the other (nothing to align) from one that crosses.
    let region_nodes: Vec<(Option<usize>, f64, bool)> = plain
        .falling
        .iter()
        .map(|r| (r, false))
        .chain(plain.rising.iter().map(|r| (r, true)))
        .map(|(region, rising)| {
            let node = region.outer.edges.first().and_then(|e| match e.colour {
                strata_core::Colour::Blue => lower_owner
                    .get(e.segment.ring as usize)
                    .filter(|&&o| o != usize::MAX)
                    .copied(),
                strata_core::Colour::Red => upper_owner
                    .get(e.segment.ring as usize)
                    .filter(|&&o| o != usize::MAX)
                    .map(|&o| n_lower + o),
            });
            (node, region.area(), rising)
        })
        .collect();
    // Forbidden pairs by polygon, and those the plain overlay already joined.
    let polygon_pair = |[l, u]: [u32; 2]| {
        let (l, u) = (
            lower_owner.get(l as usize).copied().unwrap_or(usize::MAX),
            upper_owner.get(u as usize).copied().unwrap_or(usize::MAX),
        );
        (l != usize::MAX && u != usize::MAX).then_some((l, u))
    };
    let forbidden_polygons: Vec<(usize, usize)> =
        forbidden.iter().filter_map(|&p| polygon_pair(p)).collect();
    plan.forbidden_but_overlapping = forbidden_polygons
        .iter()
        .filter(|&&(l, u)| groups.find(l) == groups.find(n_lower + u))
        .count();
    for &[l, u] in forced {
        link(&mut groups, l as usize, u as usize);
        plan.forced += usize::from(polygon_pair([l, u]).is_some());
    }
    // Proximity matching of the polygons left alone: first pairs of lonely polygons that are
    // each other's nearest lonely one (a tube that moved off its contour), then any polygon
    // still alone to its nearest polygon of the other slice, lonely or not (a branch that
    // leaves its trunk). Either match must be unambiguous and within reach.
    let nearest = |from: DVec2, candidates: &[usize], polygons: &[Polygon]| {
        let mut distances: Vec<(f64, usize)> = candidates
            .iter()
            .map(|&c| ((polygons[c].centroid - from).length(), c))
            .collect();
        distances.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        distances
    };
    let acceptable = |list: &[(f64, usize)], a: &Polygon, b: &Polygon| {
        let Some(&(distance, _)) = list.first() else {
            return false;
        };
        let clear = list
            .get(1)
            .is_none_or(|second| second.0 >= options.match_ratio * distance);
        let reach = options.match_radii * a.radius().max(b.radius());
        clear && distance <= reach && distance <= options.match_spacings * spacing
    };
    let all_lower: Vec<usize> = (0..n_lower).collect();
    let all_upper: Vec<usize> = (0..upper_polygons.len()).collect();
    for pass in 0..2 {
        let alone_lower: Vec<usize> = (0..n_lower).filter(|&p| !linked[p]).collect();
        let alone_upper: Vec<usize> = (0..upper_polygons.len())
            .filter(|&p| !linked[n_lower + p])
            .collect();
        let (lower_pool, upper_pool) = if pass == 0 {
            (&alone_lower, &alone_upper)
        } else {
            (&all_lower, &all_upper)
        };
        for (side, alone) in [(0, &alone_lower), (1, &alone_upper)] {
            for &x in alone {
                let node = if side == 0 { x } else { n_lower + x };
                if linked[node] {
                    continue;
                }
                let (own, others, pool, back_pool) = if side == 0 {
                    (&lower_polygons, &upper_polygons, upper_pool, lower_pool)
                } else {
                    (&upper_polygons, &lower_polygons, lower_pool, upper_pool)
                };
                let is_forbidden = |y: usize| {
                    let pair = if side == 0 { (x, y) } else { (y, x) };
                    forbidden_polygons.contains(&pair)
                };
                let allowed: Vec<usize> =
                    pool.iter().copied().filter(|&y| !is_forbidden(y)).collect();
                let forward = nearest(own[x].centroid, &allowed, others);
                let Some(&(_, y)) = forward.first() else {
                    continue;
                };
                if !acceptable(&forward, &own[x], &others[y]) {
                    continue;
                }
                if pass == 0 {
                    let back = nearest(others[y].centroid, back_pool, own);
                    if back.first().map(|f| f.1) != Some(x)
                        || !acceptable(&back, &others[y], &own[x])
                    {
                        continue;
                    }
                }
                let other_node = if side == 0 { n_lower + y } else { y };
                groups.join(node, other_node);
                linked[node] = true;
                linked[other_node] = true;
                let (l, u) = if side == 0 { (x, y) } else { (y, x) };
                plan.matched
                    .push([lower_polygons[l].rings[0], upper_polygons[u].rings[0]]);
            }
        }
    }
    // Groups, in order of their smallest member.
    let mut members: Vec<(usize, usize)> = (0..n_lower + upper_polygons.len())
        .map(|p| (groups.find(p), p))
        .collect();
    members.sort_unstable();
    let mut parts: Vec<Draft> = Vec::new();
    for chunk in members.chunk_by(|a, b| a.0 == b.0) {
        let mut draft = Draft::default();
        let root = chunk[0].0;
        for &(node, area, rising) in &region_nodes {
            if node.is_some_and(|n| groups.find(n) == root) {
                if rising {
                    draft.rising += area;
                } else {
                    draft.falling += area;
                }
            }
        }
        for &(_, p) in chunk {
            if p < n_lower {
                draft.lower.push(p);
            } else {
                draft.upper.push(p - n_lower);
            }
        }
        parts.push(draft);
    }
    let shift_of = |draft: &Draft| -> DVec2 {
        let side = |list: &[usize], polygons: &[Polygon]| {
            let area: f64 = list.iter().map(|&p| polygons[p].area).sum();
            let moment: DVec2 = list
                .iter()
                .map(|&p| polygons[p].area * polygons[p].centroid)
                .sum();
            (
                area,
                if area > 0.0 {
                    moment / area
                } else {
                    DVec2::ZERO
                },
            )
        };
        let (lower_area, lower_centre) = side(&draft.lower, &lower_polygons);
        let (upper_area, upper_centre) = side(&draft.upper, &upper_polygons);
        if lower_area <= 0.0 || upper_area <= 0.0 {
            return DVec2::ZERO;
        }
        // One side holding the other (a nested, shrinking or growing outline, every level of a
        // terrain) needs no alignment: the plain overlay joins them by one ring of roof.
        let overlapping = lower_area - draft.falling > 0.0;
        if overlapping && (draft.falling <= 0.0 || draft.rising <= 0.0) {
            return DVec2::ZERO;
        }
        let t = upper_centre - lower_centre;
        let radius = (lower_area.min(upper_area) / std::f64::consts::PI).sqrt();
        if t.length() < options.min_shift * radius {
            return DVec2::ZERO;
        }
        DVec2::new(
            (t.x / grid.step).round() * grid.step,
            (t.y / grid.step).round() * grid.step,
        )
    };
    for draft in &mut parts {
        draft.shift = shift_of(draft);
    }
    let rings_of = |list: &[usize], polygons: &[Polygon]| -> Vec<u32> {
        let mut rings: Vec<u32> = list
            .iter()
            .flat_map(|&p| polygons[p].rings.iter().copied())
            .collect();
        rings.sort_unstable();
        rings
    };
    let hull_of = |draft: &Draft| -> Vec<DVec2> {
        let mut points: Vec<DVec2> = Vec::new();
        for r in rings_of(&draft.lower, &lower_polygons) {
            points.extend_from_slice(&lower.rings[r as usize]);
        }
        for r in rings_of(&draft.upper, &upper_polygons) {
            points.extend(upper.rings[r as usize].iter().map(|&q| q - draft.shift));
        }
        convex_hull(points)
    };
    // Merge the unshifted groups, then any two parts that could meet, until none can.
    loop {
        let mut merged_any = false;
        let zero: Vec<usize> = (0..parts.len())
            .filter(|&i| parts[i].shift == DVec2::ZERO)
            .collect();
        if zero.len() > 1 {
            let mut base = std::mem::take(&mut parts[zero[0]]);
            for &i in zero[1..].iter().rev() {
                let other = parts.remove(i);
                base.lower.extend(other.lower);
                base.upper.extend(other.upper);
                base.falling += other.falling;
                base.rising += other.rising;
            }
            parts[zero[0]] = base;
        }
        let hulls: Vec<Vec<DVec2>> = parts.iter().map(hull_of).collect();
        'pairs: for i in 0..parts.len() {
            for j in i + 1..parts.len() {
                let d = parts[j].shift - parts[i].shift;
                let swept: Vec<DVec2> = hulls[j]
                    .iter()
                    .copied()
                    .chain(hulls[j].iter().map(|&p| p + d))
                    .collect();
                if convex_polygons_meet(&hulls[i], &convex_hull(swept)) {
                    let other = parts.remove(j);
                    parts[i].lower.extend(other.lower);
                    parts[i].upper.extend(other.upper);
                    parts[i].falling += other.falling;
                    parts[i].rising += other.rising;
                    parts[i].shift = shift_of(&parts[i]);
                    plan.merged += 1;
                    merged_any = true;
                    break 'pairs;
                }
            }
        }
        if !merged_any {
            break;
        }
    }
    // A moved contour must stay inside the grid's range; a group that would leave it keeps
    // its contours where they are.
    let limit = (crate::grid::COORD_LIMIT as f64) * grid.step;
    for draft in &mut parts {
        if draft.shift == DVec2::ZERO {
            continue;
        }
        let leaves = rings_of(&draft.upper, &upper_polygons).iter().any(|&r| {
            upper.rings[r as usize].iter().any(|&q| {
                let p = q - draft.shift - grid.origin;
                p.x.abs() > limit || p.y.abs() > limit
            })
        });
        if leaves {
            draft.shift = DVec2::ZERO;
            plan.out_of_range += 1;
        }
    }
    if parts.iter().all(|d| d.shift == DVec2::ZERO) {
        plan.parts.clear();
        return plan;
    }
    plan.parts = parts
        .iter()
        .filter(|d| !(d.lower.is_empty() && d.upper.is_empty()))
        .map(|d| LayerPart {
            lower_rings: rings_of(&d.lower, &lower_polygons),
            upper_rings: rings_of(&d.upper, &upper_polygons),
            shift: d.shift,
        })
        .collect();
    plan
}

/// A group on its way to a part: polygon indices of each slice and the shift.
#[derive(Debug, Clone, Default)]
struct Draft {
    lower: Vec<usize>,
    upper: Vec<usize>,
    shift: DVec2,
    /// Area of the plain overlay's falling and rising regions of the group.
    falling: f64,
    rising: f64,
}

/// The convex hull of `points`, counter-clockwise, by exact orientations (Andrew's monotone
/// chain); collinear points are left out.
fn convex_hull(mut points: Vec<DVec2>) -> Vec<DVec2> {
    points.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    points.dedup();
    if points.len() < 3 {
        return points;
    }
    let mut hull: Vec<DVec2> = Vec::with_capacity(points.len() + 1);
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &DVec2>> = if pass == 0 {
            Box::new(points.iter())
        } else {
            Box::new(points.iter().rev())
        };
        for &p in iter {
            while hull.len() >= start + 2
                && orient2d(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop();
    }
    hull
}

/// Whether two convex polygons (counter-clockwise, from [`convex_hull`]) share a point, decided
/// exactly: they are apart exactly when an edge of one has the other strictly on its outer side.
fn convex_polygons_meet(a: &[DVec2], b: &[DVec2]) -> bool {
    if a.is_empty() || b.is_empty() {
        return false;
    }
    let separates = |p: &[DVec2], q: &[DVec2]| {
        if p.len() < 2 {
            return false;
        }
        (0..p.len()).any(|i| {
            let (u, v) = (p[i], p[(i + 1) % p.len()]);
            q.iter().all(|&w| orient2d(u, v, w) < 0.0)
        })
    };
    // Degenerate hulls (a point or a segment): their own edges do not separate reliably, so
    // only the other polygon's edges are used (plus both for proper polygons).
    !(separates(a, b) || separates(b, a))
}

/// Overlays one part of a layer: its lower rings against its upper rings moved by
/// `−part.shift`, with the split points of each slice (where they lie on the slice) that fall
/// on those rings, holding the upper vertices `holds` allows on lower vertices within reach.
/// The result is in the aligned frame and carries `part.shift`; its ring indices are the full
/// slices'.
#[allow(clippy::too_many_arguments)]
pub fn overlay_part(
    lower: &NormalisedSlice,
    upper: &NormalisedSlice,
    grid: &Grid,
    [lower_splits, upper_splits]: [&[SplitPoint]; 2],
    part: &LayerPart,
    align: &AlignOptions,
    holds: &Holds,
    options: &OverlayOptions,
) -> Result<LayerOverlay, OverlayError> {
    let sub = |slice: &NormalisedSlice, rings: &[u32], shift: DVec2| NormalisedSlice {
        z: slice.z,
        rings: rings
            .iter()
            .map(|&r| slice.rings[r as usize].iter().map(|&p| p - shift).collect())
            .collect(),
        repairs: Vec::new(),
    };
    let local = |rings: &[u32], splits: &[SplitPoint], shift: DVec2| -> Vec<SplitPoint> {
        splits
            .iter()
            .filter_map(|s| {
                rings
                    .binary_search(&s.segment.ring)
                    .ok()
                    .map(|r| SplitPoint {
                        segment: SegmentRef {
                            ring: r as u32,
                            segment: s.segment.segment,
                        },
                        position: s.position - shift,
                    })
            })
            .collect()
    };
    let lower_part = sub(lower, &part.lower_rings, DVec2::ZERO);
    let shifted = sub(upper, &part.upper_rings, part.shift);
    let lower_extra = local(&part.lower_rings, lower_splits, DVec2::ZERO);
    let upper_extra = local(&part.upper_rings, upper_splits, part.shift);
    // A held vertex must not end a split segment: a split point lies on its segment on the
    // slice, which is not the held segment of the aligned frame. So the vertices at the ends of
    // split segments (given, or found by the overlay) are left where the shift puts them, and
    // the part is overlaid again until none is held.
    let mut keep: std::collections::HashSet<(u32, u32)> = Default::default();
    let split_ends = |splits: &[SplitPoint], slice: &NormalisedSlice| {
        splits
            .iter()
            .flat_map(|s| {
                let n = slice.rings[s.segment.ring as usize].len() as u32;
                [
                    (s.segment.ring, s.segment.segment),
                    (s.segment.ring, (s.segment.segment + 1) % n),
                ]
            })
            .collect::<Vec<_>>()
    };
    keep.extend(split_ends(&upper_extra, &shifted));
    if let Holds::AllBut(unheld) = holds {
        keep.extend(unheld.iter().filter_map(|&[ring, vertex]| {
            let local = part.upper_rings.binary_search(&ring).ok()?;
            Some((local as u32, vertex))
        }));
    }
    let (mut overlay, upper_part, moved) = loop {
        let mut upper_part = shifted.clone();
        let mut moved = if *holds == Holds::Nothing {
            Vec::new()
        } else {
            snap_onto(
                &mut upper_part,
                &lower_part,
                grid.step,
                align.snap_fraction,
                &keep,
            )
        };
        // Moving vertices must leave a valid region; where it would not, nothing is moved.
        if !moved.is_empty() && crate::check_normalised_slice(&upper_part).is_err() {
            upper_part = shifted.clone();
            moved.clear();
        }
        let overlay = overlay_layer(
            &lower_part,
            &upper_part,
            grid,
            &lower_extra,
            &upper_extra,
            options,
        )?;
        let ends = split_ends(&overlay.upper_splits, &upper_part);
        let held_ends: Vec<(u32, u32)> = ends
            .into_iter()
            .filter(|e| moved.binary_search(e).is_ok())
            .collect();
        if held_ends.is_empty() {
            break (overlay, upper_part, moved);
        }
        keep.extend(held_ends);
    };
    renumber(&mut overlay, &part.lower_rings, &part.upper_rings);
    overlay.shift = part.shift;
    overlay.moved_upper = moved
        .into_iter()
        .map(|(r, vertex)| {
            let ring = part.upper_rings[r as usize];
            MovedVertex {
                ring,
                vertex,
                position: upper.rings[ring as usize][vertex as usize],
                held_at: upper_part.rings[r as usize][vertex as usize],
            }
        })
        .collect();
    overlay.moved_upper.sort_by_key(|m| (m.ring, m.vertex));
    Ok(overlay)
}

/// Grid steps within which a moved upper vertex and a lower vertex are always taken as one
/// point of the aligned frame: the reach within which normalisation routes a contour through a
/// vertex of its own slice.
const SNAP_STEPS: f64 = 2.0;

/// The most [`snap_onto`] holds a point where upper contours touch (or one touches itself),
/// as a fraction of the shortest edge there. Where both slices' contours touch at the ends of
/// one rung, the assembled mesh gives that rung a midpoint of its own (to separate the sheets
/// that touch there), on the rung in space, not where the layer's shear puts it; holding there
/// only within rounding keeps the two together as every other point of the layer is.
const TOUCHING_SNAP_FRACTION: f64 = 1e-3;

/// Moves every vertex of `upper` (already in the aligned frame) that lies within `reach` of a
/// vertex of `lower` onto that vertex, `reach` being [`SNAP_STEPS`] grid steps or
/// `fraction` of the shortest of the two vertices' edges ([`TOUCHING_SNAP_FRACTION`] at most
/// where upper contours touch), whichever is larger. So contours the
/// shift brought within rounding of each other share their points exactly (walls) instead of
/// bounding slivers that no triangulation fills well. Upper vertices at one position move
/// together or not at all (the point where contours touch stays one point), a lower vertex
/// takes at most one upper point, no vertex moves onto the position of another upper vertex,
/// and the vertices in `keep` stay (with every vertex at their position).
/// Returns the moved vertices as (ring, vertex) of `upper`, sorted.
fn snap_onto(
    upper: &mut NormalisedSlice,
    lower: &NormalisedSlice,
    step: f64,
    fraction: f64,
    keep: &std::collections::HashSet<(u32, u32)>,
) -> Vec<(u32, u32)> {
    let shortest_edge = |ring: &[DVec2], i: usize| {
        let n = ring.len();
        (ring[(i + 1) % n] - ring[i])
            .length()
            .min((ring[i] - ring[(i + n - 1) % n]).length())
    };
    // Lower vertices with the length of their shortest edge, bucketed by cells as large as the
    // farthest reach, so that a look-up visits the 3 × 3 cells around a point.
    let mut lower_vertices: Vec<(DVec2, f64)> = Vec::new();
    for ring in &lower.rings {
        for i in 0..ring.len() {
            lower_vertices.push((ring[i], shortest_edge(ring, i)));
        }
    }
    let longest = lower_vertices.iter().map(|v| v.1).fold(0.0, f64::max);
    let cell_size = (SNAP_STEPS * step).max(fraction * longest).max(step);
    let cell = |p: DVec2| {
        (
            (p.x / cell_size).floor() as i64,
            (p.y / cell_size).floor() as i64,
        )
    };
    let mut buckets: std::collections::HashMap<(i64, i64), Vec<(DVec2, f64)>> = Default::default();
    for &(p, edge) in &lower_vertices {
        buckets.entry(cell(p)).or_default().push((p, edge));
    }
    let mut taken: std::collections::HashSet<(u64, u64)> = Default::default();
    let bits = |p: DVec2| ((p.x + 0.0).to_bits(), (p.y + 0.0).to_bits());
    // Upper vertices at one position (rings touching there, or a ring touching itself) are one
    // point of the slice: they move together onto one lower vertex or stay together, so the
    // aligned frame keeps them one point.
    let mut at_position: std::collections::HashMap<(u64, u64), Vec<(usize, usize)>> =
        Default::default();
    for (r, ring) in upper.rings.iter().enumerate() {
        for (i, &q) in ring.iter().enumerate() {
            at_position.entry(bits(q)).or_default().push((r, i));
        }
    }
    let original = upper.rings.clone();
    let mut decided: std::collections::HashSet<(u64, u64)> = Default::default();
    let mut moved = Vec::new();
    for &q in original.iter().flatten() {
        if !decided.insert(bits(q)) {
            continue;
        }
        let group = &at_position[&bits(q)];
        if group
            .iter()
            .any(|&(gr, gi)| keep.contains(&(gr as u32, gi as u32)))
        {
            continue;
        }
        let own_edge = group
            .iter()
            .map(|&(gr, gi)| shortest_edge(&upper.rings[gr], gi))
            .fold(f64::INFINITY, f64::min);
        let fraction = if group.len() > 1 {
            fraction.min(TOUCHING_SNAP_FRACTION)
        } else {
            fraction
        };
        let (cx, cy) = cell(q);
        let mut best: Option<DVec2> = None;
        for dx in -1..=1 {
            for dy in -1..=1 {
                for &(p, edge) in buckets.get(&(cx + dx, cy + dy)).into_iter().flatten() {
                    let reach = (SNAP_STEPS * step).max(fraction * own_edge.min(edge));
                    let d = (p - q).abs();
                    if d.x <= reach && d.y <= reach && p != q {
                        let closer = best.is_none_or(|b| {
                            let (e, f) = ((p - q).length_squared(), (b - q).length_squared());
                            e < f || (e == f && (p.x, p.y) < (b.x, b.y))
                        });
                        if closer {
                            best = Some(p);
                        }
                    }
                }
            }
        }
        let Some(p) = best else { continue };
        // Onto another upper vertex's position (a neighbour on its ring, or another ring's
        // vertex) the two would become one point of the aligned frame but stay two in the mesh.
        if taken.contains(&bits(p)) || at_position.contains_key(&bits(p)) {
            continue;
        }
        taken.insert(bits(p));
        for &(gr, gi) in group {
            upper.rings[gr][gi] = p;
            moved.push((gr as u32, gi as u32));
        }
    }
    moved.sort_unstable();
    moved
}

/// Maps the ring numbers of an overlay of sub-slices back to the full slices'.
fn renumber(overlay: &mut LayerOverlay, lower: &[u32], upper: &[u32]) {
    let segment = |s: &mut SegmentRef, rings: &[u32]| s.ring = rings[s.ring as usize];
    let point = |p: &mut Option<ContourPoint>, rings: &[u32]| match p {
        Some(ContourPoint::Vertex { ring, .. }) => *ring = rings[*ring as usize],
        Some(ContourPoint::OnSegment(s)) => segment(s, rings),
        None => {}
    };
    let vertex = |v: &mut BoundaryVertex| {
        point(&mut v.lower, lower);
        point(&mut v.upper, upper);
    };
    for region in overlay.falling.iter_mut().chain(overlay.rising.iter_mut()) {
        for ring in std::iter::once(&mut region.outer).chain(region.holes.iter_mut()) {
            ring.vertices.iter_mut().for_each(vertex);
            for edge in &mut ring.edges {
                match edge.colour {
                    strata_core::Colour::Blue => segment(&mut edge.segment, lower),
                    strata_core::Colour::Red => segment(&mut edge.segment, upper),
                }
            }
        }
    }
    for wall in &mut overlay.walls {
        vertex(&mut wall.start);
        vertex(&mut wall.end);
        segment(&mut wall.lower, lower);
        segment(&mut wall.upper, upper);
    }
    overlay.junctions.iter_mut().for_each(vertex);
    for s in &mut overlay.lower_splits {
        segment(&mut s.segment, lower);
    }
    for s in &mut overlay.upper_splits {
        segment(&mut s.segment, upper);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(x: f64, y: f64) -> DVec2 {
        DVec2::new(x, y)
    }

    #[test]
    fn hulls_and_their_meeting_are_exact() {
        let square = convex_hull(vec![
            p(0.0, 0.0),
            p(2.0, 0.0),
            p(2.0, 2.0),
            p(0.0, 2.0),
            p(1.0, 1.0),
        ]);
        assert_eq!(square.len(), 4);
        let apart = convex_hull(vec![p(3.0, 0.0), p(4.0, 0.0), p(4.0, 1.0)]);
        assert!(!convex_polygons_meet(&square, &apart));
        let touching = convex_hull(vec![p(2.0, 0.0), p(4.0, 0.0), p(4.0, 1.0)]);
        assert!(convex_polygons_meet(&square, &touching));
        let inside = convex_hull(vec![p(0.5, 0.5), p(1.0, 0.5), p(1.0, 1.0)]);
        assert!(convex_polygons_meet(&square, &inside));
        assert!(convex_polygons_meet(&inside, &square));
    }

    #[test]
    fn coincident_upper_vertices_are_held_together() {
        let slice = |rings: Vec<Vec<DVec2>>| NormalisedSlice {
            z: 0.0,
            rings,
            repairs: Vec::new(),
        };
        // Two squares touching at a corner in each slice; only the corner is within reach.
        let lower = slice(vec![
            vec![p(0.0, 0.0), p(10.0, 0.0), p(10.0, 10.0), p(0.0, 10.0)],
            vec![p(10.0, 10.0), p(20.0, 10.0), p(20.0, 20.0), p(10.0, 20.0)],
        ]);
        let corner = p(10.001, 10.001);
        let mut upper = slice(vec![
            vec![p(1.0, 1.0), p(10.001, 1.0), corner, p(1.0, 10.001)],
            vec![corner, p(19.0, 10.001), p(19.0, 19.0), p(10.001, 19.0)],
        ]);
        let moved = snap_onto(&mut upper, &lower, 1e-4, 1e-3, &Default::default());
        assert_eq!(moved, vec![(0, 2), (1, 0)]);
        assert_eq!(upper.rings[0][2], p(10.0, 10.0));
        assert_eq!(upper.rings[1][0], p(10.0, 10.0));
        // A vertex kept where the shift puts it keeps every vertex at its position there.
        let mut kept = slice(vec![
            vec![p(1.0, 1.0), p(10.001, 1.0), corner, p(1.0, 10.001)],
            vec![corner, p(19.0, 10.001), p(19.0, 19.0), p(10.001, 19.0)],
        ]);
        let keep = [(1, 0)].into_iter().collect();
        assert!(snap_onto(&mut kept, &lower, 1e-4, 1e-3, &keep).is_empty());
        assert_eq!(kept.rings[0][2], corner);
    }

    #[test]
    fn holds_reach_half_an_edge_but_never_onto_another_upper_vertex_nor_far_at_a_touch() {
        let slice = |rings: Vec<Vec<DVec2>>| NormalisedSlice {
            z: 0.0,
            rings,
            repairs: Vec::new(),
        };
        let lower = slice(vec![vec![
            p(0.0, 0.0),
            p(10.0, 0.0),
            p(10.0, 10.0),
            p(0.0, 10.0),
        ]]);
        // A lone vertex 0.3 from a lower corner, its edges 7.8 and 9.9 long: held.
        let lone = vec![p(3.0, 3.0), p(10.3, 0.3), p(3.0, 7.0)];
        let mut upper = slice(vec![lone.clone()]);
        assert_eq!(
            snap_onto(&mut upper, &lower, 1e-4, 0.5, &Default::default()),
            vec![(0, 1)]
        );
        assert_eq!(upper.rings[0][1], p(10.0, 0.0));
        // The same vertex where another upper ring already has a vertex on that corner: it
        // stays, or the two would be one point of the aligned frame and two in the mesh.
        let mut crowded = slice(vec![
            lone.clone(),
            vec![p(10.0, 0.0), p(14.0, 0.0), p(14.0, 4.0)],
        ]);
        assert!(snap_onto(&mut crowded, &lower, 1e-4, 0.5, &Default::default()).is_empty());
        assert_eq!(crowded.rings[0][1], p(10.3, 0.3));
        // Where two upper rings touch, 0.3 off the corner is beyond the touching reach.
        let mut touching = slice(vec![lone, vec![p(10.3, 0.3), p(14.0, 0.3), p(14.0, 4.0)]]);
        assert!(snap_onto(&mut touching, &lower, 1e-4, 0.5, &Default::default()).is_empty());
    }

    #[test]
    fn ring_containment_is_exact_on_the_boundary() {
        let ring = [p(0.0, 0.0), p(4.0, 0.0), p(4.0, 4.0), p(0.0, 4.0)];
        assert_eq!(ring_contains(&ring, p(1.0, 1.0)), Some(true));
        assert_eq!(ring_contains(&ring, p(5.0, 1.0)), Some(false));
        assert_eq!(ring_contains(&ring, p(4.0, 1.0)), None);
        assert_eq!(ring_contains(&ring, p(0.0, 4.0)), None);
    }
}
