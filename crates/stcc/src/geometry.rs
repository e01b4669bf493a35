//! Small floating-point helpers: angle measures (never used for a topological decision) and
//! Steiner point placement with an exactness flag.

use strata_core::DVec2;

/// sin² of the smallest angle of triangle `a, b, c` (any orientation), 0 for a degenerate one.
///
/// The smallest angle lies opposite the shortest edge and is at most 60°, where sine is
/// increasing, so comparing these values compares smallest angles — without a transcendental
/// function per triangle. `sin θ = |cross| / (|p| |q|)` with `p, q` the two longer edges.
#[inline]
pub(crate) fn min_angle_sin2(a: DVec2, b: DVec2, c: DVec2) -> f64 {
    let ab = b - a;
    let bc = c - b;
    let ca = a - c;
    let (l_ab, l_bc, l_ca) = (
        ab.length_squared(),
        bc.length_squared(),
        ca.length_squared(),
    );
    let cross = ab.perp_dot(-ca);
    // The two longer edges: drop the shortest.
    let (p, q) = if l_ab <= l_bc && l_ab <= l_ca {
        (l_bc, l_ca)
    } else if l_bc <= l_ca {
        (l_ab, l_ca)
    } else {
        (l_ab, l_bc)
    };
    if p == 0.0 || q == 0.0 {
        return 0.0;
    }
    // Divide before multiplying so that large coordinates do not overflow.
    ((cross / p) * (cross / q)).min(1.0)
}

/// The angle (radians) whose sine squared is `sin2`, for angles in [0°, 90°].
#[inline]
pub(crate) fn angle_from_sin2(sin2: f64) -> f64 {
    sin2.clamp(0.0, 1.0).sqrt().asin()
}

/// The smallest angle of a triangle in radians.
#[cfg(test)]
pub(crate) fn min_angle(a: DVec2, b: DVec2, c: DVec2) -> f64 {
    angle_from_sin2(min_angle_sin2(a, b, c))
}

/// The midpoint of `a` and `b`, and whether it is exact.
///
/// For grid points with headroom (the overlay's contract) the sum and the halving are exact, so
/// every sub-triangle built on midpoints has exactly the orientation sign of its parent. When the
/// sum had to round (coordinates near the end of f64's precision) the caller re-checks
/// orientations exactly.
#[inline]
pub(crate) fn midpoint(a: DVec2, b: DVec2) -> (DVec2, bool) {
    let (sx, ex) = two_sum(a.x, b.x);
    let (sy, ey) = two_sum(a.y, b.y);
    let m = DVec2::new(sx * 0.5, sy * 0.5);
    // Halving is exact unless the sum is subnormal; doubling back detects that.
    let exact = ex == 0.0 && ey == 0.0 && m.x * 2.0 == sx && m.y * 2.0 == sy;
    (m, exact)
}

/// Knuth's TwoSum: `s = fl(a + b)` and the exact rounding error `a + b - s`.
#[inline]
fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    let bv = s - a;
    let av = s - bv;
    (s, (a - av) + (b - bv))
}

/// The incentre of triangle `a, b, c`: the point whose sub-triangles `(a, b, I)`, `(b, c, I)`,
/// `(c, a, I)` halve the triangle's angles, so their smallest angle is exactly half the
/// triangle's. Never exact in general; the caller checks orientations exactly.
pub(crate) fn incentre(a: DVec2, b: DVec2, c: DVec2) -> DVec2 {
    let la = (c - b).length();
    let lb = (a - c).length();
    let lc = (b - a).length();
    let sum = la + lb + lc;
    // Relative to `a` so that a large offset does not cost precision.
    a + ((b - a) * lb + (c - a) * lc) / sum
}

/// Neumaier's compensated sum: accurate to about one rounding of the result for the sums of
/// millions of terms the checkers form.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct CompensatedSum {
    sum: f64,
    compensation: f64,
}

impl CompensatedSum {
    #[inline]
    pub(crate) fn add(&mut self, x: f64) {
        let t = self.sum + x;
        if self.sum.abs() >= x.abs() {
            self.compensation += (self.sum - t) + x;
        } else {
            self.compensation += (x - t) + self.sum;
        }
        self.sum = t;
    }

    pub(crate) fn value(self) -> f64 {
        self.sum + self.compensation
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn deg(x: f64) -> f64 {
        x.to_degrees()
    }

    #[test]
    fn min_angle_of_known_triangles() {
        let eq = min_angle(
            DVec2::ZERO,
            DVec2::new(1.0, 0.0),
            DVec2::new(0.5, 3f64.sqrt() / 2.0),
        );
        assert!((deg(eq) - 60.0).abs() < 1e-9);
        let right = min_angle(DVec2::ZERO, DVec2::new(2.0, 0.0), DVec2::new(0.0, 1.0));
        assert!((right - 0.5f64.atan()).abs() < 1e-12);
        // Orientation does not matter; degenerate gives 0.
        let cw = min_angle(DVec2::ZERO, DVec2::new(0.0, 1.0), DVec2::new(2.0, 0.0));
        assert!((cw - right).abs() < 1e-15);
        assert_eq!(min_angle(DVec2::ZERO, DVec2::ONE, DVec2::ONE * 2.0), 0.0);
        // Huge coordinates do not overflow.
        let big = min_angle(
            DVec2::new(1e150, 0.0),
            DVec2::new(3e150, 0.0),
            DVec2::new(1e150, 1e150),
        );
        assert!((big - 0.5f64.atan()).abs() < 1e-12);
    }

    #[test]
    fn midpoint_exactness_is_detected() {
        let (m, exact) = midpoint(DVec2::new(1.0, 2.0), DVec2::new(2.0, 5.0));
        assert_eq!(m, DVec2::new(1.5, 3.5));
        assert!(exact);
        let big = 2f64.powi(53);
        let (_, exact) = midpoint(DVec2::new(big, 0.0), DVec2::new(1.0, 0.0));
        assert!(!exact);
        let tiny = f64::from_bits(1); // smallest subnormal
        let (_, exact) = midpoint(DVec2::new(tiny, 0.0), DVec2::ZERO);
        assert!(!exact);
    }

    #[test]
    fn incentre_halves_the_angles() {
        let (a, b, c) = (DVec2::ZERO, DVec2::new(4.0, 0.0), DVec2::new(1.0, 2.0));
        let i = incentre(a, b, c);
        let angle = |p: DVec2, q: DVec2, r: DVec2| (q - p).angle_to(r - p).abs();
        assert!((angle(a, b, i) * 2.0 - angle(a, b, c)).abs() < 1e-12);
        assert!((angle(b, c, i) * 2.0 - angle(b, c, a)).abs() < 1e-12);
    }

    #[test]
    fn compensated_sum_beats_naive() {
        let mut s = CompensatedSum::default();
        s.add(1e16);
        for _ in 0..1000 {
            s.add(1.0);
        }
        s.add(-1e16);
        assert_eq!(s.value(), 1000.0);
    }
}
