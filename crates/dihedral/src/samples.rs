//! Closed meshes to optimise in tests, benches and docs, shaped like Strata's output and like
//! the paper's test data. Deterministic: the same arguments give the same mesh.
//!
//! - [`staircase_stack`]: pixel-staircase contours (digital discs, optionally with a hole) on
//!   parallel slices, joined layer by layer the way Strata joins them: each layer's region
//!   between the two contours is triangulated (ears at staircase corners, then rungs), every
//!   internal edge gets a green midpoint lifted to mid height (paper §2 steps 2a–2b), equal
//!   contours become vertical walls, and the end slices get flat caps;
//! - [`tent`]: a flat convex base under a roof whose green points sit at mid height over the
//!   base's diagonals (Strata's tent cap), with sharp ridges when the roof is high;
//! - [`icosphere`] and [`perturb_along_normals`]: noisy closed surfaces of genus 0; with
//!   [`strata_core::checks::samples::torus`], of genus 1.
//!
//! Contour vertices get [`VertexClass::Contour`] and lie exactly at their slice's `z`; green
//! points and cap centres get [`VertexClass::Steiner`]. These are test inputs, not a
//! reconstruction: the generators check nothing, and the tests check every mesh they use.

use std::collections::BTreeMap;
use std::f64::consts::TAU;

use strata_core::checks::edge_uses;
use strata_core::{DVec2, DVec3, TriMesh, VertexClass, orient2d};

use crate::predicates::{segments_meet_2d, triangle_contains_2d};

/// A small deterministic random source (SplitMix64).
#[derive(Debug, Clone)]
pub struct Noise(u64);

impl Noise {
    /// A source with the given seed.
    pub fn new(seed: u64) -> Noise {
        Noise(seed)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[0, 1)`.
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in `[-1, 1)`.
    pub fn signed(&mut self) -> f64 {
        2.0 * self.unit() - 1.0
    }
}

/// A sphere made by subdividing an icosahedron `subdivisions` times (`20 · 4^s` triangles), all
/// vertices [`VertexClass::Steiner`].
pub fn icosphere(subdivisions: u32, radius: f64) -> TriMesh {
    let g = (1.0 + 5f64.sqrt()) / 2.0;
    let mut mesh = TriMesh::default();
    for p in [
        [-1.0, g, 0.0],
        [1.0, g, 0.0],
        [-1.0, -g, 0.0],
        [1.0, -g, 0.0],
        [0.0, -1.0, g],
        [0.0, 1.0, g],
        [0.0, -1.0, -g],
        [0.0, 1.0, -g],
        [g, 0.0, -1.0],
        [g, 0.0, 1.0],
        [-g, 0.0, -1.0],
        [-g, 0.0, 1.0],
    ] {
        mesh.push_vertex(DVec3::from(p).normalize() * radius, VertexClass::Steiner);
    }
    mesh.triangles = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..subdivisions {
        let mut midpoints: BTreeMap<(u32, u32), u32> = BTreeMap::new();
        let mut mid = |mesh: &mut TriMesh, a: u32, b: u32| {
            *midpoints.entry((a.min(b), a.max(b))).or_insert_with(|| {
                let p = (mesh.positions[a as usize] + mesh.positions[b as usize]) * 0.5;
                mesh.push_vertex(p.normalize() * radius, VertexClass::Steiner)
            })
        };
        let old = std::mem::take(&mut mesh.triangles);
        for [a, b, c] in old {
            let (ab, bc, ca) = (
                mid(&mut mesh, a, b),
                mid(&mut mesh, b, c),
                mid(&mut mesh, c, a),
            );
            mesh.triangles
                .extend([[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]);
        }
    }
    mesh
}

/// Mean length of the mesh's edges (0 for a mesh without edges).
pub fn mean_edge_length(mesh: &TriMesh) -> f64 {
    let edges = edge_uses(mesh);
    if edges.is_empty() {
        return 0.0;
    }
    let total: f64 = edges
        .iter()
        .map(|e| mesh.positions[e.edge[0] as usize].distance(mesh.positions[e.edge[1] as usize]))
        .sum();
    total / edges.len() as f64
}

/// Moves every vertex that is not on a contour along its (area-weighted) normal by a uniform
/// random amount in `[-amplitude, amplitude)`. Small amplitudes (well under the local feature
/// size) keep the surface free of self-intersections; the tests check.
pub fn perturb_along_normals(mesh: &mut TriMesh, amplitude: f64, seed: u64) {
    let mut normals = vec![DVec3::ZERO; mesh.positions.len()];
    for t in 0..mesh.triangles.len() {
        let [a, b, c] = mesh.corners(t);
        let n = (b - a).cross(c - a);
        for &v in &mesh.triangles[t] {
            normals[v as usize] += n;
        }
    }
    let mut noise = Noise::new(seed);
    for (v, n) in normals.into_iter().enumerate() {
        let shift = noise.signed() * amplitude;
        if !mesh.classes[v].is_on_contour() {
            mesh.positions[v] += n.normalize_or_zero() * shift;
        }
    }
}

/// The core torus with every vertex moved along its normal by up to `relative_noise` times the
/// mean edge length.
pub fn noisy_torus(
    major: f64,
    minor: f64,
    n: u32,
    m: u32,
    relative_noise: f64,
    seed: u64,
) -> TriMesh {
    let mut mesh = strata_core::checks::samples::torus(major, minor, n, m);
    let amplitude = relative_noise * mean_edge_length(&mesh);
    perturb_along_normals(&mut mesh, amplitude, seed);
    mesh
}

/// A perturbed icosphere: [`icosphere`] with every vertex moved along its normal by up to
/// `relative_noise` times the mean edge length.
pub fn noisy_icosphere(subdivisions: u32, radius: f64, relative_noise: f64, seed: u64) -> TriMesh {
    let mut mesh = icosphere(subdivisions, radius);
    let amplitude = relative_noise * mean_edge_length(&mesh);
    perturb_along_normals(&mut mesh, amplitude, seed);
    mesh
}

/// The boundary of the pixels whose centres lie inside the ellipse with semi-axes `rx, ry`
/// (in pixels) centred on a pixel corner: a counter-clockwise staircase ring with integer
/// coordinates and no collinear vertices. Empty when no pixel is inside.
pub fn digital_ellipse(rx: f64, ry: f64) -> Vec<DVec2> {
    // Pixels 0..half[j] right of the axis in row j (rows j ≥ 0 above the axis; symmetric).
    let half: Vec<i64> = (0..)
        .map(|j: i64| {
            let y = (j as f64 + 0.5) / ry;
            if y >= 1.0 {
                0
            } else {
                (rx * (1.0 - y * y).sqrt() + 0.5).floor() as i64
            }
        })
        .take_while(|&h| h > 0)
        .collect();
    let rows = half.len() as i64;
    if rows == 0 {
        return Vec::new();
    }
    let width = |j: i64| half[if j >= 0 { j } else { -1 - j } as usize];
    let mut ring = Vec::new();
    for j in -rows..rows {
        ring.push((width(j), j));
        ring.push((width(j), j + 1));
    }
    for j in (-rows..rows).rev() {
        ring.push((-width(j), j + 1));
        ring.push((-width(j), j));
    }
    let points: Vec<DVec2> = ring
        .into_iter()
        .map(|(x, y)| DVec2::new(x as f64, y as f64))
        .collect();
    simplify_ring(points)
}

/// Drops repeated and collinear vertices of a closed ring (decided exactly).
fn simplify_ring(mut ring: Vec<DVec2>) -> Vec<DVec2> {
    loop {
        let n = ring.len();
        let keep: Vec<bool> = (0..n)
            .map(|i| {
                let (prev, p, next) = (ring[(i + n - 1) % n], ring[i], ring[(i + 1) % n]);
                p != next && orient2d(prev, p, next) != 0.0
            })
            .collect();
        if keep.iter().all(|&k| k) || n < 3 {
            return ring;
        }
        ring = ring
            .into_iter()
            .zip(keep)
            .filter_map(|(p, k)| k.then_some(p))
            .collect();
    }
}

/// Offset of the holes' staircase from the outlines', in pixels (both axes).
const HOLE_OFFSET: f64 = 0.5;

/// One slice of a [`StaircaseStack`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StackSlice {
    /// Height of the slice.
    pub z: f64,
    /// Semi-axes (pixels) of the digital ellipse bounding the slice's region.
    pub outer: [f64; 2],
    /// Semi-axes of a hole, if any (strictly inside `outer`), centred half a pixel off the
    /// outline's centre in x and y.
    pub hole: Option<[f64; 2]>,
}

/// A stack of concentric pixel-staircase contours. Between neighbouring slices the outer
/// contours (and the holes) must either be equal (they become a wall) or nested with at least
/// two pixels between them (they bound a region), and every slice has a hole or none does.
#[derive(Debug, Clone, PartialEq)]
pub struct StaircaseStack {
    /// The slices, bottom to top.
    pub slices: Vec<StackSlice>,
    /// Size of a pixel.
    pub pixel: f64,
    /// Height of the green points within a layer, as a fraction of the layer (Strata: 0.5).
    pub green_height: f64,
    /// Corners of a contour whose two edges are at most this many pixels long are cut off as
    /// ears of the layer's triangulation (so their diagonal's green midpoint pops up).
    pub ear_pixels: f64,
}

/// The staircase stack as one closed mesh: see the [module docs](self).
pub fn staircase_stack(stack: &StaircaseStack) -> TriMesh {
    let mut mesh = TriMesh::default();
    let rings: Vec<(Vec<u32>, Option<Vec<u32>>)> = stack
        .slices
        .iter()
        .map(|s| {
            let mut ring = |[rx, ry]: [f64; 2], offset: f64| -> Vec<u32> {
                digital_ellipse(rx, ry)
                    .into_iter()
                    .map(|p| {
                        let q = (p + DVec2::splat(offset)) * stack.pixel;
                        mesh.push_vertex(DVec3::new(q.x, q.y, s.z), VertexClass::Contour)
                    })
                    .collect()
            };
            // Holes sit half a pixel off the outlines' grid, so that no hole vertex is collinear
            // with an outline's run (the flat annulus caps are zipped, not Delaunay-triangulated).
            (ring(s.outer, 0.0), s.hole.map(|h| ring(h, HOLE_OFFSET)))
        })
        .collect();
    let ear = stack.ear_pixels * stack.pixel;
    for k in 0..stack.slices.len().saturating_sub(1) {
        let (lo, hi) = (&stack.slices[k], &stack.slices[k + 1]);
        let zs = (lo.z, hi.z);
        join_rings(
            &mut mesh,
            &rings[k].0,
            &rings[k + 1].0,
            lo.outer[0] > hi.outer[0],
            false,
            zs,
            stack.green_height,
            ear,
        );
        if let (Some(a), Some(b), Some(ha), Some(hb)) =
            (&rings[k].1, &rings[k + 1].1, lo.hole, hi.hole)
        {
            join_rings(
                &mut mesh,
                a,
                b,
                ha[0] > hb[0],
                true,
                zs,
                stack.green_height,
                ear,
            );
        }
    }
    for (end, up) in [(0, false), (stack.slices.len().saturating_sub(1), true)] {
        let Some(slice) = stack.slices.get(end) else {
            continue;
        };
        let (outer, hole) = &rings[end];
        let points = |ids: &[u32]| -> Vec<DVec2> {
            ids.iter()
                .map(|&v| mesh.positions[v as usize].truncate())
                .collect()
        };
        let cap: Vec<[u32; 3]> = match hole {
            None => {
                let centre = mesh.push_vertex(DVec3::new(0.0, 0.0, slice.z), VertexClass::Steiner);
                (0..outer.len())
                    .map(|i| [centre, outer[i], outer[(i + 1) % outer.len()]])
                    .collect()
            }
            Some(hole) => {
                let mut pts = points(outer);
                pts.extend(points(hole));
                let ids: Vec<u32> = outer.iter().chain(hole.iter()).copied().collect();
                let o: Vec<usize> = (0..outer.len()).collect();
                let h: Vec<usize> = (outer.len()..ids.len()).collect();
                zip_by_angle(&pts, &o, &h)
                    .into_iter()
                    .map(|t| t.map(|i| ids[i]))
                    .collect()
            }
        };
        for t in cap {
            mesh.triangles.push(if up { t } else { [t[0], t[2], t[1]] });
        }
    }
    mesh
}

/// Joins the rings `lower` (at `z.0`) and `upper` (at `z.1`): a wall when they are equal,
/// otherwise the lifted triangulation of the region between them. `lower_is_outer` says which
/// ring is the larger; `hole` that the solid lies outside the rings.
#[allow(clippy::too_many_arguments)]
fn join_rings(
    mesh: &mut TriMesh,
    lower: &[u32],
    upper: &[u32],
    lower_is_outer: bool,
    hole: bool,
    z: (f64, f64),
    green_height: f64,
    ear: f64,
) {
    let flat = |v: u32| mesh.positions[v as usize].truncate();
    let same =
        lower.len() == upper.len() && lower.iter().zip(upper).all(|(&a, &b)| flat(a) == flat(b));
    if same {
        let n = lower.len();
        for i in 0..n {
            let (l0, l1, u0, u1) = (lower[i], lower[(i + 1) % n], upper[i], upper[(i + 1) % n]);
            let quad = [[l0, l1, u1], [l0, u1, u0]];
            for t in quad {
                mesh.triangles
                    .push(if hole { [t[0], t[2], t[1]] } else { t });
            }
        }
        return;
    }
    let ids: Vec<u32> = lower.iter().chain(upper).copied().collect();
    let points: Vec<DVec2> = ids.iter().map(|&v| flat(v)).collect();
    let lower_idx: Vec<usize> = (0..lower.len()).collect();
    let upper_idx: Vec<usize> = (lower.len()..ids.len()).collect();
    let (outer, inner) = if lower_is_outer {
        (lower_idx, upper_idx)
    } else {
        (upper_idx, lower_idx)
    };
    let triangles = band_triangulation(&points, &outer, &inner, ear);
    // The region faces up when it belongs to the lower slice (a falling region): the lower
    // ring outside for a solid's outline, inside for a hole.
    let falling = lower_is_outer != hole;
    lift_region(mesh, &points, &ids, &triangles, z, green_height, !falling);
}

/// A triangulation of the region between the star-shaped rings `outer` and `inner` (indices
/// into `points`, both counter-clockwise around the origin): ears at short convex corners of
/// either ring, then rungs merged by angle. Triangles are counter-clockwise.
fn band_triangulation(
    points: &[DVec2],
    outer: &[usize],
    inner: &[usize],
    ear: f64,
) -> Vec<[usize; 3]> {
    let mut triangles = Vec::new();
    let outer = cut_ears(points, outer, inner, ear, true, &mut triangles);
    let inner = cut_ears(points, inner, &outer, ear, false, &mut triangles);
    triangles.extend(zip_by_angle(points, &outer, &inner));
    triangles
}

/// Cuts ears off `ring` at corners convex towards the region (left turns of an outer ring,
/// right turns of an inner one) whose edges are at most `ear` long, never two in a row, and only
/// where the ear holds no vertex of `other` and its diagonal crosses none of `other`'s edges.
/// Returns the ring without the ear tips.
fn cut_ears(
    points: &[DVec2],
    ring: &[usize],
    other: &[usize],
    ear: f64,
    outer: bool,
    triangles: &mut Vec<[usize; 3]>,
) -> Vec<usize> {
    let n = ring.len();
    let mut tip = vec![false; n];
    for i in 0..n {
        let (a, b, c) = (ring[(i + n - 1) % n], ring[i], ring[(i + 1) % n]);
        let (pa, pb, pc) = (points[a], points[b], points[c]);
        let turn = orient2d(pa, pb, pc);
        let convex = if outer { turn > 0.0 } else { turn < 0.0 };
        if !convex
            || tip[(i + n - 1) % n]
            || (i + 1 == n && tip[0])
            || pa.distance(pb) > ear
            || pb.distance(pc) > ear
        {
            continue;
        }
        let tri = if outer { [a, b, c] } else { [c, b, a] };
        let corners = tri.map(|v| points[v]);
        let m = other.len();
        let blocked = (0..m).any(|j| {
            let (p, q) = (points[other[j]], points[other[(j + 1) % m]]);
            triangle_contains_2d(corners, p) || segments_meet_2d(p, q, pa, pc)
        });
        if !blocked {
            tip[i] = true;
            triangles.push(tri);
        }
    }
    ring.iter()
        .zip(&tip)
        .filter_map(|(&v, &t)| (!t).then_some(v))
        .collect()
}

/// Triangulates the region between two star-shaped counter-clockwise rings around the origin by
/// merging their vertices by angle, each step taking the triangle whose new rung crosses no ring
/// edge (the angle order decides when both qualify). Triangles are counter-clockwise.
fn zip_by_angle(points: &[DVec2], outer: &[usize], inner: &[usize]) -> Vec<[usize; 3]> {
    let angle = |v: usize| {
        let p = points[v];
        let a = p.y.atan2(p.x);
        if a < 0.0 { a + TAU } else { a }
    };
    let ring_edges: Vec<(usize, usize)> = [outer, inner]
        .iter()
        .flat_map(|r| (0..r.len()).map(move |k| (r[k], r[(k + 1) % r.len()])))
        .collect();
    // A rung is usable when it meets no ring edge except at its own ends.
    let clear = |x: usize, y: usize| {
        ring_edges.iter().all(|&(u, w)| {
            u == x
                || u == y
                || w == x
                || w == y
                || !segments_meet_2d(points[x], points[y], points[u], points[w])
        })
    };
    let rotate = |ring: &[usize], first: usize| -> Vec<usize> {
        ring[first..]
            .iter()
            .chain(&ring[..first])
            .copied()
            .collect()
    };
    let first_outer = (0..outer.len())
        .min_by(|&x, &y| angle(outer[x]).total_cmp(&angle(outer[y])))
        .unwrap_or(0);
    let o = rotate(outer, first_outer);
    let gap = |v: usize| {
        let d = (angle(v) - angle(o[0])).abs();
        d.min(TAU - d)
    };
    let mut by_gap: Vec<usize> = (0..inner.len()).collect();
    by_gap.sort_by(|&x, &y| gap(inner[x]).total_cmp(&gap(inner[y])));
    let first_inner = by_gap
        .iter()
        .copied()
        .find(|&k| clear(o[0], inner[k]))
        .unwrap_or(0);
    let i = rotate(inner, first_inner);
    // Angles unwrapped from the starting rung.
    let unwrapped = |ring: &[usize]| -> Vec<f64> {
        let base = angle(o[0]) - TAU / 2.0;
        let mut a: Vec<f64> = ring
            .iter()
            .map(|&v| base + (angle(v) - base).rem_euclid(TAU))
            .collect();
        for k in 1..a.len() {
            while a[k] < a[k - 1] {
                a[k] += TAU;
            }
        }
        a.push(a[0] + TAU);
        a
    };
    let (oa, ia) = (unwrapped(&o), unwrapped(&i));
    let (n, m) = (o.len(), i.len());
    let (mut p, mut q) = (0, 0);
    let mut triangles = Vec::with_capacity(n + m);
    while p < n || q < m {
        let by_outer = [i[q % m], o[p % n], o[(p + 1) % n]];
        let by_inner = [i[q % m], o[p % n], i[(q + 1) % m]];
        let usable = |t: [usize; 3], rung: (usize, usize)| {
            orient2d(points[t[0]], points[t[1]], points[t[2]]) > 0.0 && clear(rung.0, rung.1)
        };
        let outer_ok = p < n && usable(by_outer, (i[q % m], o[(p + 1) % n]));
        let inner_ok = q < m && usable(by_inner, (o[p % n], i[(q + 1) % m]));
        let prefer_outer = q == m || (p < n && oa[p + 1] <= ia[q + 1]);
        let advance_outer = match (outer_ok, inner_ok) {
            (true, false) => true,
            (false, true) => false,
            _ => prefer_outer,
        };
        if advance_outer {
            triangles.push(by_outer);
            p += 1;
        } else {
            triangles.push(by_inner);
            q += 1;
        }
    }
    triangles
}

/// Lifts a counter-clockwise 2D triangulation of a layer's region whose vertices all lie on the
/// two contours (mesh vertices `ids`, already at their slice's height): every
/// internal edge gets a green midpoint at `z.0 + green_height · (z.1 − z.0)` and each triangle
/// is split by how many of its edges got one (paper §2 steps 2a–2b). `flip` reverses the
/// triangles (a region facing down).
#[allow(clippy::too_many_arguments)]
fn lift_region(
    mesh: &mut TriMesh,
    points: &[DVec2],
    ids: &[u32],
    triangles: &[[usize; 3]],
    z: (f64, f64),
    green_height: f64,
    flip: bool,
) {
    let key = |a: usize, b: usize| (a.min(b), a.max(b));
    let mut uses: BTreeMap<(usize, usize), u32> = BTreeMap::new();
    for t in triangles {
        for s in 0..3 {
            *uses.entry(key(t[s], t[(s + 1) % 3])).or_default() += 1;
        }
    }
    let green_z = z.0 + green_height * (z.1 - z.0);
    let mut green: BTreeMap<(usize, usize), u32> = BTreeMap::new();
    for (&(a, b), &count) in &uses {
        if count == 2 {
            let m = (points[a] + points[b]) * 0.5;
            green.insert(
                (a, b),
                mesh.push_vertex(m.extend(green_z), VertexClass::Steiner),
            );
        }
    }
    for t in triangles {
        let v = t.map(|i| ids[i]);
        let mid: [Option<u32>; 3] =
            [0, 1, 2].map(|s| green.get(&key(t[s], t[(s + 1) % 3])).copied());
        let mut out: Vec<[u32; 3]> = Vec::new();
        match mid.iter().filter(|m| m.is_some()).count() {
            0 => out.push(v),
            1 => {
                let s = (0..3).find(|&s| mid[s].is_some()).unwrap_or(0);
                let m = mid[s].unwrap_or(v[s]);
                out.push([v[s], m, v[(s + 2) % 3]]);
                out.push([m, v[(s + 1) % 3], v[(s + 2) % 3]]);
            }
            2 => {
                // Edges s and s + 1 have midpoints; edge s + 2 is on the boundary.
                let s = (0..3)
                    .find(|&s| mid[s].is_none())
                    .map_or(0, |b| (b + 1) % 3);
                let (m0, m1) = (mid[s].unwrap_or(v[s]), mid[(s + 1) % 3].unwrap_or(v[s]));
                let (a, b, c) = (v[s], v[(s + 1) % 3], v[(s + 2) % 3]);
                out.push([m0, b, m1]);
                let (pa, pc) = (points[t[s]], points[t[(s + 2) % 3]]);
                let pm0 = (points[t[s]] + points[t[(s + 1) % 3]]) * 0.5;
                let pm1 = (points[t[(s + 1) % 3]] + points[t[(s + 2) % 3]]) * 0.5;
                if pa.distance(pm1) <= pm0.distance(pc) {
                    out.extend([[a, m0, m1], [a, m1, c]]);
                } else {
                    out.extend([[a, m0, c], [m0, m1, c]]);
                }
            }
            _ => {
                let [m0, m1, m2] = mid.map(|m| m.unwrap_or(0));
                out.extend([[v[0], m0, m2], [m0, v[1], m1], [m2, m1, v[2]], [m0, m1, m2]]);
            }
        }
        for tri in out {
            mesh.triangles
                .push(if flip { [tri[0], tri[2], tri[1]] } else { tri });
        }
    }
}

/// A tent: the convex counter-clockwise polygon `base` at height `z`, closed by a flat floor
/// and by a roof over the same zigzag triangulation whose diagonals' green midpoints are lifted
/// to `z + green_height · height` (Strata's tent cap over an empty slice at `z + height`).
pub fn tent(base: &[DVec2], z: f64, height: f64, green_height: f64) -> TriMesh {
    let mut mesh = TriMesh::default();
    let ids: Vec<u32> = base
        .iter()
        .map(|p| mesh.push_vertex(p.extend(z), VertexClass::Contour))
        .collect();
    let n = base.len();
    let first = (0..n)
        .min_by(|&a, &b| base[a].x.total_cmp(&base[b].x))
        .unwrap_or(0);
    let at = |k: usize| (first + k) % n;
    // Zigzag from the leftmost vertex: (lo, lo+1, hi), then (lo+1, hi-1, hi), ...
    let mut triangles = Vec::new();
    let (mut lo, mut hi) = (0, n - 1);
    let mut forward = true;
    while hi > lo + 1 {
        if forward {
            triangles.push([at(lo), at(lo + 1), at(hi)]);
            lo += 1;
        } else {
            triangles.push([at(lo), at(hi - 1), at(hi)]);
            hi -= 1;
        }
        forward = !forward;
    }
    for t in &triangles {
        mesh.triangles.push([ids[t[0]], ids[t[2]], ids[t[1]]]);
    }
    lift_region(
        &mut mesh,
        base,
        &ids,
        &triangles,
        (z, z + height),
        green_height,
        false,
    );
    mesh
}

/// `n` points on the ellipse with semi-axes `axes`, at angles jittered by up to ±40 % of the
/// spacing around `n` even steps: a convex counter-clockwise polygon without near-collinear
/// neighbours.
pub fn random_convex_polygon(n: usize, axes: [f64; 2], seed: u64) -> Vec<DVec2> {
    let mut noise = Noise::new(seed);
    (0..n)
        .map(|k| {
            let a = (k as f64 + 0.5 + 0.4 * noise.signed()) * TAU / n as f64;
            DVec2::new(axes[0] * a.cos(), axes[1] * a.sin())
        })
        .collect()
}

/// A staircase stack of slices `spacing` apart whose outlines (and holes) have the given radii
/// in pixels (`ry = aspect · rx`).
pub fn staircase_radii(
    outer: &[f64],
    holes: Option<&[f64]>,
    aspect: f64,
    spacing: f64,
    pixel: f64,
) -> StaircaseStack {
    StaircaseStack {
        slices: outer
            .iter()
            .enumerate()
            .map(|(k, &r)| StackSlice {
                z: k as f64 * spacing,
                outer: [r, r * aspect],
                hole: holes.map(|h| [h[k], h[k] * aspect]),
            })
            .collect(),
        pixel,
        green_height: 0.5,
        ear_pixels: 1.5,
    }
}

/// The named sample meshes the tests, the `measure` example and docs/QUALITY.md use:
///
/// - `staircase ellipsoid`: 8 pixel-staircase slices (1 mm pixels, 2.5 mm apart) of an
///   ellipsoid-like solid with a wall in the middle;
/// - `staircase torus`: 6 slices of a ring torus (0.5 mm pixels, 2 mm apart), walls in the
///   middle and flat annulus caps;
/// - `tent`: a 5 × 1 convex 32-gon under a tent roof 3 high (green points at 1.5);
/// - `perturbed icosphere`: 1280 triangles, normal noise up to 0.5 edge lengths;
/// - `noisy torus`: the core torus 64 × 32, normal noise up to 0.5 edge lengths.
pub fn fixtures() -> Vec<(&'static str, TriMesh)> {
    let ellipsoid = staircase_radii(
        &[6.0, 10.0, 13.0, 15.0, 15.0, 13.0, 10.0, 6.0],
        None,
        0.8,
        2.5,
        1.0,
    );
    let torus = staircase_radii(
        &[24.0, 30.0, 34.0, 34.0, 30.0, 24.0],
        Some(&[14.0, 9.0, 6.0, 6.0, 9.0, 14.0]),
        1.0,
        2.0,
        0.5,
    );
    vec![
        ("staircase ellipsoid", staircase_stack(&ellipsoid)),
        ("staircase torus", staircase_stack(&torus)),
        (
            "tent",
            tent(&random_convex_polygon(32, [5.0, 1.0], 11), 0.0, 3.0, 0.5),
        ),
        ("perturbed icosphere", noisy_icosphere(3, 1.0, 0.5, 5)),
        ("noisy torus", noisy_torus(3.0, 1.0, 64, 32, 0.5, 5)),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use strata_core::checks::check_mesh;

    #[test]
    fn digital_disc_is_a_staircase() {
        let ring = digital_ellipse(3.0, 3.0);
        // Rows of 3, 3, 2 pixels right of the axis above it (and mirrored): a run at x = 3 from
        // y = -2 to 2, then one step in each corner.
        assert!(
            ring.iter()
                .all(|p| p.x.fract() == 0.0 && p.y.fract() == 0.0)
        );
        assert_eq!(strata_core::signed_area2(&ring), 2.0 * 32.0);
        assert_eq!(ring.len(), 12);
        assert!(ring.contains(&DVec2::new(3.0, 2.0)) && ring.contains(&DVec2::new(2.0, 3.0)));
        assert!(!ring.contains(&DVec2::new(3.0, 0.0)));
        assert!(digital_ellipse(0.3, 0.3).is_empty());
    }

    #[test]
    fn samples_are_valid_solids() {
        let stack = staircase_radii(&[6.0, 9.3, 9.3, 5.5], None, 0.85, 2.0, 1.0);
        let torus_stack = staircase_radii(
            &[12.0, 15.0, 15.0, 12.0],
            Some(&[7.0, 4.5, 4.5, 7.0]),
            1.0,
            2.0,
            0.5,
        );
        let base = random_convex_polygon(24, [5.0, 1.0], 7);
        for (name, mesh, genus) in [
            ("stack", staircase_stack(&stack), 0),
            ("torus stack", staircase_stack(&torus_stack), 1),
            ("tent", tent(&base, 0.0, 3.0, 0.5), 0),
            ("icosphere", noisy_icosphere(2, 1.0, 0.3, 1), 0),
            ("torus", noisy_torus(3.0, 1.0, 24, 12, 0.3, 1), 1),
        ] {
            let check = check_mesh(&mesh);
            for t in strata_core::checks::degenerate_triangles(&mesh) {
                eprintln!("{name}: degenerate {t} {:?}", mesh.corners(t));
            }
            assert!(check.is_valid_solid(), "{name}: {check:?}");
            assert_eq!(check.genus(), Some(genus), "{name}");
            assert_eq!(check.non_manifold_vertices, 0, "{name}");
            let bad = crate::self_intersections(&mesh);
            for [t, u] in bad.iter().take(4) {
                eprintln!(
                    "{name}: {t} {:?} {:?} / {u} {:?} {:?}",
                    mesh.triangles[*t as usize],
                    mesh.corners(*t as usize),
                    mesh.triangles[*u as usize],
                    mesh.corners(*u as usize)
                );
            }
            assert!(bad.is_empty(), "{name}: {} pairs", bad.len());
        }
    }
}
