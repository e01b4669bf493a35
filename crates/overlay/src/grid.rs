//! The object's integer grid: choosing it, and converting between grid points and positions.

use std::hash::{BuildHasherDefault, Hasher};

use i_overlay::i_float::int::point::IntPoint;
use strata_core::{ContourObject, DVec2, Grid};

use crate::{OverlayError, OverlayOptions};

/// A grid point in i_overlay's integer type.
pub(crate) type IPoint = IntPoint<i32>;

/// Largest absolute grid coordinate handed to i_overlay: its `i32` engine requires every
/// coordinate in `-2^30 ..= 2^30 - 1`.
pub(crate) const COORD_LIMIT: i64 = (1 << 30) - 1;

/// `v` against segment `a → b`, exactly: `Some((along, off))` when `v` projects strictly inside
/// the segment (`along`, the dot product with `b − a`, is in `(0, |b − a|²)`) and lies within
/// `reach` grid steps of its line (`off`, the cross product, has `off² ≤ reach² |b − a|²`).
#[inline]
pub(crate) fn near_segment(a: IPoint, b: IPoint, v: IPoint, reach: i128) -> Option<(i128, i128)> {
    let d = (i128::from(b.x - a.x), i128::from(b.y - a.y));
    let w = (i128::from(v.x - a.x), i128::from(v.y - a.y));
    let len2 = d.0 * d.0 + d.1 * d.1;
    let (along, off) = (d.0 * w.0 + d.1 * w.1, d.0 * w.1 - d.1 * w.0);
    (along > 0 && along < len2 && off * off <= reach * reach * len2).then_some((along, off))
}

/// A total order key of a grid point: sorting by it sorts by `(x, y)`.
#[inline]
pub(crate) fn key(p: IPoint) -> u64 {
    let x = (p.x as u32) ^ 0x8000_0000;
    let y = (p.y as u32) ^ 0x8000_0000;
    (u64::from(x) << 32) | u64::from(y)
}

/// The point of a [`key`].
#[inline]
pub(crate) fn point_of_key(k: u64) -> IPoint {
    let x = ((k >> 32) as u32 ^ 0x8000_0000) as i32;
    let y = ((k & 0xffff_ffff) as u32 ^ 0x8000_0000) as i32;
    IPoint::new(x, y)
}

/// A multiplicative hasher for grid keys (they are already well mixed in their high and low
/// halves). Used only for look-ups: no output ever depends on a hash map's iteration order.
#[derive(Default, Clone, Copy)]
pub(crate) struct KeyHasher(u64);

const HASH_SEED: u64 = 0x517c_c1b7_2722_0a95;

impl Hasher for KeyHasher {
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(u64::from(b));
        }
    }

    #[inline]
    fn write_u32(&mut self, i: u32) {
        self.write_u64(u64::from(i));
    }

    #[inline]
    fn write_u64(&mut self, i: u64) {
        self.0 = (self.0.rotate_left(5) ^ i).wrapping_mul(HASH_SEED);
    }

    #[inline]
    fn finish(&self) -> u64 {
        self.0
    }
}

/// A hash map keyed by grid keys (or small tuples of them).
pub(crate) type KeyMap<K, V> = std::collections::HashMap<K, V, BuildHasherDefault<KeyHasher>>;

/// A validated [`Grid`] with exact conversions.
#[derive(Debug, Clone, Copy)]
pub(crate) struct GridMap {
    grid: Grid,
}

impl GridMap {
    /// Checks that `grid` is a power-of-two grid whose origin is a grid point.
    pub(crate) fn new(grid: &Grid) -> Result<Self, OverlayError> {
        let invalid = || OverlayError::InvalidGrid {
            origin: grid.origin,
            step: grid.step,
        };
        if !(grid.step.is_normal() && grid.step > 0.0 && is_power_of_two(grid.step)) {
            return Err(invalid());
        }
        if !grid.origin.is_finite()
            || (grid.origin.x / grid.step).fract() != 0.0
            || (grid.origin.y / grid.step).fract() != 0.0
        {
            return Err(invalid());
        }
        Ok(GridMap { grid: *grid })
    }

    /// The grid point nearest to `p`, or `None` when `p` is not finite or lies outside the range
    /// the integer engine accepts.
    pub(crate) fn snap(&self, p: DVec2) -> Option<IPoint> {
        if !p.is_finite() {
            return None;
        }
        let [x, y] = self.grid.snap(p);
        if x.abs() > COORD_LIMIT || y.abs() > COORD_LIMIT {
            return None;
        }
        Some(IPoint::new(x as i32, y as i32))
    }

    /// The grid point at `p` when `p` is exactly a grid point in range, else `None`.
    pub(crate) fn exact(&self, p: DVec2) -> Option<IPoint> {
        let q = self.snap(p)?;
        (self.position(q) == p).then_some(q)
    }

    /// The exact position of a grid point.
    #[inline]
    pub(crate) fn position(&self, q: IPoint) -> DVec2 {
        self.grid.position([i64::from(q.x), i64::from(q.y)])
    }
}

fn is_power_of_two(x: f64) -> bool {
    const MANTISSA: u64 = (1 << 52) - 1;
    x.is_normal() && x.to_bits() & MANTISSA == 0
}

/// The largest power of two `≤ x`, for positive normal `x`.
fn pow2_floor(x: f64) -> f64 {
    const EXPONENT: u64 = 0x7ff0_0000_0000_0000;
    f64::from_bits(x.to_bits() & EXPONENT)
}

/// The smallest power of two `≥ x`, for positive normal `x`.
fn pow2_ceil(x: f64) -> f64 {
    let floor = pow2_floor(x);
    if floor == x { floor } else { floor * 2.0 }
}

/// Chooses the grid for a whole object: all its slices share it, so positions in neighbouring
/// layers are comparable bit for bit.
///
/// The step is the smallest power of two with `extent / step ≤ 2^grid_bits` (`extent` = the
/// larger side of the object's bounding box), so it lies in `[2^-grid_bits, 2^(1-grid_bits))`
/// of the extent; but it is never finer than `2^-46` of the power of two just below the largest
/// absolute coordinate, so that every grid point near the object is an exact `f64` and so are
/// the points STCC places at a half or a quarter of a step (midpoints, midpoints of midpoints),
/// with room to spare for the ones it must round (incentres). That floor only decides for an
/// object smaller than 2^-16 of its distance from the origin (at 2^-51, the floor before,
/// rounded Steiner points of such objects flipped triangles in about 1 of 300 generated hard
/// stacks). The origin
/// is the grid point nearest the box centre, which keeps every grid coordinate of the object
/// within `±(2^(grid_bits-1) + 1)`, inside the integer engine's range.
///
/// An object without points gets the unit grid.
pub fn choose_grid(object: &ContourObject, options: &OverlayOptions) -> Result<Grid, OverlayError> {
    options.validate()?;
    let mut min = DVec2::splat(f64::INFINITY);
    let mut max = DVec2::splat(f64::NEG_INFINITY);
    for (slice_index, slice) in object.slices.iter().enumerate() {
        for (ring, r) in slice.rings.iter().enumerate() {
            for (point, p) in r.points.iter().enumerate() {
                if !p.is_finite() {
                    return Err(OverlayError::NonFinite {
                        slice: Some(slice_index),
                        z: slice.z,
                        ring,
                        point,
                    });
                }
                min = min.min(*p);
                max = max.max(*p);
            }
        }
    }
    if min.x > max.x {
        return Ok(Grid {
            origin: DVec2::ZERO,
            step: 1.0,
        });
    }
    let extent = (max - min).max_element();
    let max_abs = min.abs().max(max.abs()).max_element();
    // Keep every multiple of a 32nd of the step up to 2^(E+2) > 2·max_abs exact (53 bits of
    // mantissa), where 2^E ≤ max_abs.
    let exact_floor = if max_abs.is_normal() {
        pow2_floor(max_abs) * 2f64.powi(-46)
    } else {
        f64::MIN_POSITIVE
    };
    let resolution = 2f64.powi(options.grid_bits as i32);
    let from_extent = extent / resolution;
    let step = if from_extent.is_normal() {
        pow2_ceil(from_extent).max(exact_floor)
    } else {
        exact_floor
    }
    .max(f64::MIN_POSITIVE);
    let centre = (min + max) * 0.5;
    let origin = (centre / step).round() * step;
    Ok(Grid { origin, step })
}

#[cfg(test)]
mod tests {
    use super::*;
    use strata_core::{Ring, Slice};

    fn object(points: &[[f64; 2]]) -> ContourObject {
        ContourObject {
            name: "o".into(),
            slices: vec![Slice {
                z: 0.0,
                rings: vec![Ring::new(
                    points.iter().map(|p| DVec2::new(p[0], p[1])).collect(),
                )],
            }],
        }
    }

    #[test]
    fn key_orders_like_points() {
        let pts = [
            IPoint::new(-5, 3),
            IPoint::new(-5, -3),
            IPoint::new(0, 0),
            IPoint::new(7, -1 << 30),
            IPoint::new(-(1 << 30), 1 << 29),
        ];
        for a in pts {
            assert_eq!(point_of_key(key(a)), a);
            for b in pts {
                assert_eq!(key(a).cmp(&key(b)), (a.x, a.y).cmp(&(b.x, b.y)));
            }
        }
    }

    #[test]
    fn grid_bounds_hold() {
        let options = OverlayOptions::default();
        let o = object(&[[1000.25, -3.0], [1012.0, -3.0], [1012.0, 5.5]]);
        let grid = choose_grid(&o, &options).unwrap();
        let map = GridMap::new(&grid).unwrap();
        let extent = 12.0 - 0.25;
        assert!(grid.step >= extent * 2f64.powi(-30));
        assert!(grid.step < extent * 2f64.powi(-29));
        for p in &o.slices[0].rings[0].points {
            let q = map.snap(*p).unwrap();
            assert!(i64::from(q.x).abs() <= (1 << 29) + 1);
            assert!(i64::from(q.y).abs() <= (1 << 29) + 1);
            assert_eq!(map.exact(map.position(q)), Some(q));
        }
    }

    #[test]
    fn grid_is_never_finer_than_the_coordinates() {
        // A tiny object far from the origin: the f64 spacing decides.
        let o = object(&[[1e9, 1e9], [1e9 + 1e-6, 1e9], [1e9, 1e9 + 1e-6]]);
        let grid = choose_grid(&o, &OverlayOptions::default()).unwrap();
        assert!(grid.step >= 2f64.powi(29 - 46));
        let map = GridMap::new(&grid).unwrap();
        let q = map.snap(DVec2::new(1e9 + 1e-6, 1e9)).unwrap();
        assert_eq!(map.exact(map.position(q)), Some(q));
    }

    #[test]
    fn non_finite_points_are_named() {
        let o = object(&[[0.0, 0.0], [f64::NAN, 1.0], [1.0, 1.0]]);
        assert_eq!(
            choose_grid(&o, &OverlayOptions::default()),
            Err(OverlayError::NonFinite {
                slice: Some(0),
                z: 0.0,
                ring: 0,
                point: 1
            })
        );
    }

    #[test]
    fn invalid_grids_are_rejected() {
        for (origin, step) in [
            (DVec2::ZERO, 0.3),
            (DVec2::ZERO, 0.0),
            (DVec2::new(0.5, 0.0), 1.0),
            (DVec2::ZERO, f64::INFINITY),
        ] {
            assert!(GridMap::new(&Grid { origin, step }).is_err());
        }
        assert!(
            GridMap::new(&Grid {
                origin: DVec2::new(0.5, -1.5),
                step: 0.5
            })
            .is_ok()
        );
    }
}
