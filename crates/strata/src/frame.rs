//! The object's local frame, and the input's own coordinates in the mesh it writes.
//!
//! Every stage runs on the object translated by `−origin` ([`Frame::local_object`]), a coarse
//! point near its centre, so that the stages' floating-point work (Steiner points, heights,
//! alignment shears) has the precision of the object's own size, not of its distance from the
//! origin. The overlay grid is the one the object has where it is
//! ([`strata_overlay::choose_grid`] on the input), moved with it: its integer coordinates, and
//! so every topological decision, are those of the untranslated object, and each of its points
//! translates back exactly.
//!
//! After assembly [`Frame::restore`] gives every mesh vertex at the grid point of an input
//! vertex (on that vertex's slice) the input vertex's own coordinates, bit for bit (the first
//! input vertex of the slice, in file order, when several snapped to one grid point), a vertex
//! off the slice planes on the vertical through such a grid point (a wall's rung, a tent's
//! apex) that input vertex's x and y, so that walls the grid made vertical stay so, and every
//! other vertex its position translated back (exact for grid points; Steiner points are rounded
//! once). Welding happened before, by grid identity, so vertices that are one stay one.
//! Whether those moves are harmless is for [`strata_dihedral::check_moves`] to say: the facade
//! only keeps the books.

use std::collections::HashMap;

use strata_core::{ContourObject, DVec2, DVec3, Grid, Ring, Slice, TriMesh};

use crate::StageError;
use crate::report::CoordinatesReport;

/// Where an object's stages run: translated by `−origin`, on `grid`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Frame {
    /// The translation from the frame to the input's coordinates (z is never translated).
    pub(crate) origin: DVec2,
    /// The object's overlay grid, in the frame.
    pub(crate) grid: Grid,
}

impl Frame {
    /// The frame of an object whose overlay grid (in the input's coordinates) is `grid`: the
    /// origin is the grid's own origin (the grid point nearest the object's centre) rounded to
    /// a multiple of the smallest power of two not below the object's size (and the step), so
    /// it is 0 for an object around the origin, a round number otherwise, and always a grid
    /// point, so that the grid moves with the object exactly.
    pub(crate) fn new(object: &ContourObject, grid: Grid) -> Frame {
        let size = extent(object).max(grid.step);
        let unit = pow2_at_least(size);
        let origin = if unit.is_finite() {
            // + 0: no −0 in the report.
            (grid.origin / unit).round() * unit + DVec2::ZERO
        } else {
            DVec2::ZERO
        };
        Frame {
            origin,
            grid: Grid {
                // Both are multiples of the step and the difference is small: exact.
                origin: grid.origin - origin,
                step: grid.step,
            },
        }
    }

    /// `object` in the frame (every point translated by `−origin`, rounded once where the
    /// difference is not representable, which only happens below the grid's resolution).
    pub(crate) fn local_object(&self, object: &ContourObject) -> ContourObject {
        ContourObject {
            name: object.name.clone(),
            slices: object
                .slices
                .iter()
                .map(|slice| Slice {
                    z: slice.z,
                    rings: slice
                        .rings
                        .iter()
                        .map(|ring| {
                            Ring::new(ring.points.iter().map(|&p| p - self.origin).collect())
                        })
                        .collect(),
                })
                .collect(),
        }
    }

    /// Moves `mesh` (built in the frame from `object` in the frame) to the input's coordinates:
    /// every vertex at the grid point of an input vertex of the slice at its height gets that
    /// input vertex's coordinates from `object`; a vertex between (or beyond) the slices on the
    /// vertical through such a grid point gets the input vertex's x and y, when the slices
    /// around it agree on one; every other vertex gets its position translated back. Returns the positions before (in the frame), the vertices whose position is not
    /// the exact translation of where the stages put them, and the figures of the report.
    pub(crate) fn restore(&self, object: &ContourObject, mesh: &mut TriMesh) -> Restored {
        let bits = |z: f64| (z + 0.0).to_bits();
        let slice_of: HashMap<u64, usize> = object
            .slices
            .iter()
            .enumerate()
            .map(|(k, s)| (bits(s.z), k))
            .collect();
        // The input vertex each grid point of each slice came from: the first to snap to it.
        let mut source: HashMap<(usize, [i64; 2]), DVec2> = HashMap::new();
        for (k, slice) in object.slices.iter().enumerate() {
            for p in slice.rings.iter().flat_map(|r| &r.points) {
                let q = self.grid.snap(*p - self.origin);
                source.entry((k, q)).or_insert(*p);
            }
        }
        let before = mesh.positions.clone();
        let mut report = CoordinatesReport {
            frame_origin: [self.origin.x, self.origin.y],
            ..CoordinatesReport::default()
        };
        let mut moved = Vec::new();
        let mut is_input = vec![false; mesh.positions.len()];
        let mut move_length = vec![0.0; mesh.positions.len()];
        let zs: Vec<f64> = object.slices.iter().map(|s| s.z).collect();
        for (v, p) in mesh.positions.iter_mut().enumerate() {
            let local = p.truncate();
            let q = self.grid.snap(local);
            let on_grid = self.grid.position(q) == local;
            let on_slice = slice_of.get(&bits(p.z)).copied();
            let input = match on_slice {
                Some(k) => on_grid.then(|| source.get(&(k, q)).copied()).flatten(),
                // Off the slice planes, a vertex on the vertical through an input vertex's grid
                // point (a wall's rung, a tent's apex) follows that input vertex, so that the
                // walls the grid made vertical stay vertical: the input vertex of the slices
                // that bound its z, when they agree.
                None => on_grid
                    .then(|| {
                        let above = zs.partition_point(|&z| z < p.z);
                        let around = [above.checked_sub(1), Some(above)];
                        let found: Vec<DVec2> = around
                            .into_iter()
                            .flatten()
                            .filter_map(|k| source.get(&(k, q)).copied())
                            .collect();
                        match found.as_slice() {
                            [one] => Some(*one),
                            [a, b] if a == b => Some(*a),
                            _ => None,
                        }
                    })
                    .flatten(),
            };
            let (x, ex) = two_sum(local.x, self.origin.x);
            let (y, ey) = two_sum(local.y, self.origin.y);
            let (world, off) = match input {
                Some(input) => {
                    if on_slice.is_some() {
                        report.input_vertices += 1;
                        is_input[v] = true;
                    }
                    // How far the input lies from the exact translation of the grid point.
                    let off = DVec2::new((input.x - x) - ex, (input.y - y) - ey);
                    (input, off)
                }
                None => (DVec2::new(x, y), DVec2::new(-ex, -ey)),
            };
            if off != DVec2::ZERO {
                moved.push(v as u32);
                report.largest_move = report.largest_move.max(off.length());
                move_length[v] = off.length();
            }
            *p = DVec3::new(world.x, world.y, p.z);
        }
        report.moved_vertices = moved.len();
        Restored {
            before,
            moved,
            is_input,
            move_length,
            report,
        }
    }
}

impl Frame {
    /// [`Frame::restore`], then [`strata_dihedral::check_moves`] on what it moved: the report's
    /// figures and the positions before (in the frame), or the error that no mesh may be made
    /// when a move flipped a triangle or made two meet.
    pub(crate) fn restore_and_check(
        &self,
        object: &ContourObject,
        mesh: &mut TriMesh,
    ) -> Result<(CoordinatesReport, Vec<DVec3>), StageError> {
        let Restored {
            before,
            mut moved,
            is_input,
            mut move_length,
            mut report,
        } = self.restore(object, mesh);
        let mut check = strata_dihedral::check_moves(&before, mesh, &moved);
        // Copies at one position stay together: every decision below is per position before.
        let key = |p: DVec3| [p.x, p.y, p.z].map(|c| (c + 0.0).to_bits());
        // Which of the two doubles around its exact translation each coordinate of a point
        // that is not a grid point takes (bit 0: x, bit 1: y; 0 is the rounded translation).
        let mut rounding: HashMap<[u64; 3], u8> = HashMap::new();
        let mut rounds = 0;
        while !check.is_clean() && rounds < MAX_KEEP_ROUNDS {
            // Where the surface folds more tightly than the moves (Steiner points a fraction
            // of a grid step from a contour vertex), the moves that broke it are taken back:
            // those vertices keep their grid point, translated back exactly, and the report
            // counts them. A point that is no grid point cannot be translated back exactly
            // (far from the origin, a Steiner point a fraction of an ulp from a wall collapses
            // onto it when rounded): it tries the other double around its exact translation,
            // coordinate by coordinate, round after round.
            let mut back: Vec<u32> = check
                .flipped
                .iter()
                .chain(check.new_conflicts.iter().flatten())
                .flat_map(|&t| mesh.triangles[t as usize])
                .filter(|v| moved.binary_search(v).is_ok())
                .collect();
            back.sort_unstable();
            back.dedup();
            let mut keys: HashMap<[u64; 3], bool> = HashMap::new();
            for &v in &back {
                let p = before[v as usize];
                let translated = mesh.positions[v as usize]
                    == DVec3::new(p.x + self.origin.x, p.y + self.origin.y, p.z);
                // Already at its rounded translation: only another rounding is left to try.
                let retry = translated || rounding.contains_key(&key(p));
                *keys.entry(key(p)).or_default() |= retry;
            }
            for (k, &retry) in &keys {
                if retry {
                    let choice = rounding.entry(*k).or_default();
                    *choice = (*choice + 1) % 4;
                }
            }
            let mut still_moved = Vec::with_capacity(moved.len());
            for &v in &moved {
                let p = before[v as usize];
                let Some(&retry) = keys.get(&key(p)) else {
                    still_moved.push(v);
                    continue;
                };
                let choice = if retry { rounding[&key(p)] } else { 0 };
                let (x, ex) = two_sum(p.x, self.origin.x);
                let (y, ey) = two_sum(p.y, self.origin.y);
                let chosen_x = if choice & 1 != 0 { toward(x, ex) } else { x };
                let chosen_y = if choice & 2 != 0 { toward(y, ey) } else { y };
                mesh.positions[v as usize] = DVec3::new(chosen_x, chosen_y, p.z);
                if is_input[v as usize] && !retry {
                    report.kept_on_grid += 1;
                }
                // Exact for a grid point; a Steiner point rounded by the translation stays moved.
                if ex != 0.0 || ey != 0.0 {
                    // The chosen double differs from the rounded one by an ulp or not at all
                    // (exact), and the rounded one from the exact translation by the error.
                    let off = DVec2::new((chosen_x - x) - ex, (chosen_y - y) - ey);
                    move_length[v as usize] = off.length();
                    still_moved.push(v);
                } else {
                    move_length[v as usize] = 0.0;
                }
            }
            moved = still_moved;
            check = strata_dihedral::check_moves(&before, mesh, &moved);
            rounds += 1;
        }
        let first = check
            .flipped
            .first()
            .copied()
            .or_else(|| check.new_conflicts.first().map(|pair| pair[0]));
        if let Some(t) = first {
            return Err(StageError::ExactCoordinates {
                flipped: check.flipped.len(),
                intersecting: check.new_conflicts.len(),
                near: mesh.corners(t as usize)[0],
            });
        }
        report.moved_vertices = moved.len();
        report.largest_move = moved
            .iter()
            .map(|&v| move_length[v as usize])
            .fold(0.0, f64::max);
        report.triangles_checked = check.triangles_checked;
        report.verdict = "clean";
        Ok((report, before))
    }
}

/// How many times [`Frame::restore_and_check`] takes back the moves that broke the surface
/// before giving up (each round takes back every move near a problem and gives each point that
/// is no grid point near one its next rounding; one round has sufficed for grid points in
/// every case seen, and a point's four roundings take four).
const MAX_KEEP_ROUNDS: usize = 8;

/// What [`Frame::restore`] did.
pub(crate) struct Restored {
    /// Every vertex's position before, in the frame.
    pub(crate) before: Vec<DVec3>,
    /// The vertices (ascending) whose position is not the exact translation of the one before.
    pub(crate) moved: Vec<u32>,
    /// Per vertex: it is an input vertex given its input coordinates (on its slice).
    pub(crate) is_input: Vec<bool>,
    /// Per vertex: how far it is from the exact translation of its position before.
    pub(crate) move_length: Vec<f64>,
    /// The figures the report shows (the check's fields are left for the caller).
    pub(crate) report: CoordinatesReport,
}

/// `a + b` rounded, and the rounding error: `a + b = sum + error` exactly (Knuth's TwoSum).
fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let sum = a + b;
    let b_virtual = sum - a;
    let a_virtual = sum - b_virtual;
    (sum, (a - a_virtual) + (b - b_virtual))
}

/// The double next to `x` on the side of `x + error` (`x` itself when `error` is 0): the other
/// candidate for a rounded sum whose exact remainder is `error`.
fn toward(x: f64, error: f64) -> f64 {
    if error > 0.0 {
        x.next_up()
    } else if error < 0.0 {
        x.next_down()
    } else {
        x
    }
}

/// The larger side of the object's bounding box (0 for an object without points).
fn extent(object: &ContourObject) -> f64 {
    let mut lo = DVec2::splat(f64::INFINITY);
    let mut hi = DVec2::splat(f64::NEG_INFINITY);
    for p in object
        .slices
        .iter()
        .flat_map(|s| &s.rings)
        .flat_map(|r| &r.points)
    {
        lo = lo.min(*p);
        hi = hi.max(*p);
    }
    if lo.x > hi.x {
        0.0
    } else {
        (hi - lo).max_element()
    }
}

/// The smallest power of two `≥ x`, for positive finite `x` (infinite beyond `f64`'s range).
fn pow2_at_least(x: f64) -> f64 {
    let floor = f64::from_bits(x.to_bits() & 0x7ff0_0000_0000_0000);
    if floor >= x { floor } else { floor * 2.0 }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn object(points: &[[f64; 2]], zs: &[f64]) -> ContourObject {
        ContourObject {
            name: "o".into(),
            slices: zs
                .iter()
                .map(|&z| Slice {
                    z,
                    rings: vec![Ring::new(
                        points.iter().map(|p| DVec2::new(p[0], p[1])).collect(),
                    )],
                })
                .collect(),
        }
    }

    fn frame_of(o: &ContourObject) -> Frame {
        let grid = strata_overlay::choose_grid(o, &Default::default()).unwrap();
        Frame::new(o, grid)
    }

    #[test]
    fn an_object_around_the_origin_is_not_moved() {
        let o = object(&[[-1.0, -1.0], [2.0, -1.0], [0.5, 3.0]], &[0.0]);
        let frame = frame_of(&o);
        assert_eq!(frame.origin, DVec2::ZERO);
        assert_eq!(frame.local_object(&o), o);
    }

    #[test]
    fn a_far_object_gets_a_round_origin_and_the_same_grid_points() {
        let points = [
            [512_345.67, 9_876_543.21],
            [512_360.01, 9_876_543.5],
            [512_350.0, 9_876_560.0],
        ];
        let o = object(&points, &[0.0, 2.5]);
        let world = strata_overlay::choose_grid(&o, &Default::default()).unwrap();
        let frame = Frame::new(&o, world);
        // A multiple of 32 (the object is about 20 units across), near the object.
        assert_eq!(frame.origin % 32.0, DVec2::ZERO);
        assert!(
            (frame.origin - DVec2::new(512_350.0, 9_876_550.0))
                .abs()
                .max_element()
                < 32.0
        );
        // The same grid point, whichever frame it is found in.
        let local = frame.local_object(&o);
        for (p, l) in o.slices[0].rings[0]
            .points
            .iter()
            .zip(&local.slices[0].rings[0].points)
        {
            assert_eq!(world.snap(*p), frame.grid.snap(*l));
            assert_eq!(
                frame.grid.position(frame.grid.snap(*l)) + frame.origin,
                world.position(world.snap(*p))
            );
        }
    }

    #[test]
    fn restore_gives_input_vertices_their_coordinates_and_translates_the_rest() {
        let points = [
            [512_345.67, 9_876_543.21],
            [512_360.01, 9_876_543.5],
            [512_350.0, 9_876_560.0],
        ];
        let o = object(&points, &[0.0, 2.5]);
        let frame = frame_of(&o);
        let local = frame.local_object(&o);
        let snapped = |p: DVec2| frame.grid.position(frame.grid.snap(p));
        let mut mesh = TriMesh::default();
        let class = strata_core::VertexClass::Contour;
        for (k, slice) in local.slices.iter().enumerate() {
            for &p in &slice.rings[0].points {
                mesh.push_vertex(snapped(p).extend(slice.z), class);
            }
            // A grid point that is no input vertex, and a Steiner point off the grid.
            let a = slice.rings[0].points[0];
            let b = slice.rings[0].points[1];
            mesh.push_vertex(snapped((a + b) / 2.0).extend(slice.z), class);
            mesh.push_vertex(
                ((a + b) / 3.0 + DVec2::splat(k as f64 * 1e-9)).extend(1.0),
                class,
            );
        }
        let positions = mesh.positions.clone();
        let restored = frame.restore(&o, &mut mesh);
        assert_eq!(restored.before, positions);
        for (k, slice) in o.slices.iter().enumerate() {
            for (i, p) in slice.rings[0].points.iter().enumerate() {
                assert_eq!(mesh.positions[5 * k + i], p.extend(slice.z));
            }
            // The grid point translates back exactly.
            let grid_point = positions[5 * k + 3];
            assert_eq!(
                mesh.positions[5 * k + 3],
                (grid_point.truncate() + frame.origin).extend(slice.z)
            );
        }
        assert_eq!(restored.report.input_vertices, 6);
        // An input vertex moved exactly when it is not its grid point (the third point, with
        // whole coordinates, is one); grid points that are no input vertex never move.
        for (k, slice) in o.slices.iter().enumerate() {
            for (i, p) in slice.rings[0].points.iter().enumerate() {
                let v = (5 * k + i) as u32;
                let on_grid = *p == positions[v as usize].truncate() + frame.origin;
                assert_eq!(restored.moved.contains(&v), !on_grid, "slice {k} point {i}");
                assert_eq!(on_grid, i == 2);
            }
            assert!(!restored.moved.contains(&(5 * k as u32 + 3)));
        }
        assert!(restored.report.largest_move > 0.0);
        assert!(restored.report.largest_move <= frame.grid.step);
    }
}
