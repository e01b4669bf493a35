//! Shared helpers of the overlay tests: building slices, running a layer end to end with every
//! check, and geo's BooleanOps as the independent area oracle.
#![allow(dead_code, clippy::unwrap_used)] // shared by several test binaries; tests unwrap

use geo::{Area, BooleanOps, Coord, LineString, MultiPolygon, Polygon};
use strata_core::{
    ContourObject, DVec2, Grid, LayerOverlay, NormalisedSlice, Ring, SegmentRef, Slice, SplitPoint,
};
use strata_overlay::{
    OverlayOptions, check_layer_overlay, check_normalised_slice, choose_grid, cut_contours,
    normalise_slice, overlay_layer,
};

pub type Rings = Vec<Vec<[f64; 2]>>;

pub fn slice(z: f64, rings: &[Vec<[f64; 2]>]) -> Slice {
    Slice {
        z,
        rings: rings
            .iter()
            .map(|r| Ring::new(r.iter().map(|p| DVec2::new(p[0], p[1])).collect()))
            .collect(),
    }
}

pub fn rect(x0: f64, y0: f64, x1: f64, y1: f64) -> Vec<[f64; 2]> {
    vec![[x0, y0], [x1, y0], [x1, y1], [x0, y1]]
}

/// A pixel-staircase contour (the lower slice of the staircase fixtures).
pub fn staircase_lower() -> Vec<[f64; 2]> {
    vec![
        [0.0, 0.0],
        [3.0, 0.0],
        [3.0, 1.0],
        [4.0, 1.0],
        [4.0, 3.0],
        [2.0, 3.0],
        [2.0, 2.0],
        [0.0, 2.0],
    ]
}

/// The staircase one slice up: it shares the bottom run (with extra collinear vertices) and
/// parts of the sides with [`staircase_lower`].
pub fn staircase_upper() -> Vec<[f64; 2]> {
    vec![
        [0.0, 0.0],
        [1.0, 0.0],
        [2.0, 0.0],
        [3.0, 0.0],
        [3.0, 2.0],
        [4.0, 2.0],
        [4.0, 3.0],
        [1.0, 3.0],
        [1.0, 2.0],
        [0.0, 2.0],
    ]
}

/// A normalised layer and its overlay.
pub struct Layer {
    pub grid: Grid,
    pub lower: NormalisedSlice,
    pub upper: NormalisedSlice,
    pub overlay: LayerOverlay,
}

/// geo's even-odd region of a normalised slice: every ring as a polygon of its own.
pub fn geo_region(slice: &NormalisedSlice) -> MultiPolygon<f64> {
    MultiPolygon::new(
        slice
            .rings
            .iter()
            .map(|r| {
                Polygon::new(
                    LineString::new(r.iter().map(|p| Coord { x: p.x, y: p.y }).collect()),
                    vec![],
                )
            })
            .collect(),
    )
}

/// Areas of P_lower \ P_upper and P_upper \ P_lower by geo's BooleanOps.
pub fn oracle_areas(lower: &NormalisedSlice, upper: &NormalisedSlice) -> (f64, f64) {
    let (l, u) = (geo_region(lower), geo_region(upper));
    (
        l.difference(&u).unsigned_area(),
        u.difference(&l).unsigned_area(),
    )
}

/// Normalises both slices on one grid, overlays them and runs every check: slice validity, the
/// layer contract, areas against geo, the split fixpoint — at the default grid resolution and at
/// [`ORACLE_GRID_BITS`].
pub fn run(lower: &[Vec<[f64; 2]>], upper: &[Vec<[f64; 2]>]) -> Layer {
    try_run(lower, upper).unwrap_or_else(|e| panic!("{e}\nlower {lower:?}\nupper {upper:?}"))
}

/// A grid resolution at which geo represents every one of our grid points exactly: geo's float
/// API snaps to a power-of-two grid of 2^-29 of (the next power of two above) the bounding box's
/// half-size around its centre; two bits coarser than that, our points (multiples of our step,
/// so their box centre a multiple of half a step) all lie on geo's grid.
pub const ORACLE_GRID_BITS: u32 = 28;

pub fn try_run(lower: &[Vec<[f64; 2]>], upper: &[Vec<[f64; 2]>]) -> Result<Layer, String> {
    let exact = try_run_with(lower, upper, ORACLE_GRID_BITS, true)
        .map_err(|e| format!("grid_bits {ORACLE_GRID_BITS}: {e}"))?;
    let default_bits = OverlayOptions::default().grid_bits;
    try_run_with(lower, upper, default_bits, false)
        .map_err(|e| format!("grid_bits {default_bits}: {e}"))?;
    Ok(exact)
}

pub fn try_run_with(
    lower: &[Vec<[f64; 2]>],
    upper: &[Vec<[f64; 2]>],
    grid_bits: u32,
    exact_oracle: bool,
) -> Result<Layer, String> {
    let options = OverlayOptions { grid_bits };
    let object = ContourObject {
        name: "test".into(),
        slices: vec![slice(0.0, lower), slice(1.0, upper)],
    };
    let grid = choose_grid(&object, &options).map_err(|e| e.to_string())?;
    let l = normalise_slice(&object.slices[0], &grid, &options).map_err(|e| e.to_string())?;
    let u = normalise_slice(&object.slices[1], &grid, &options).map_err(|e| e.to_string())?;
    check_normalised_slice(&l).map_err(|e| format!("lower normalised: {e}"))?;
    check_normalised_slice(&u).map_err(|e| format!("upper normalised: {e}"))?;
    let layer = check_pair(&grid, &l, &u, &options, exact_oracle)?;
    Ok(Layer {
        grid,
        lower: l,
        upper: u,
        overlay: layer,
    })
}

/// Overlays two normalised slices and checks everything about the result.
pub fn check_pair(
    grid: &Grid,
    l: &NormalisedSlice,
    u: &NormalisedSlice,
    options: &OverlayOptions,
    exact_oracle: bool,
) -> Result<LayerOverlay, String> {
    let overlay = overlay_layer(l, u, grid, &[], &[], options).map_err(|e| e.to_string())?;
    check_layer_overlay(l, u, &overlay).map_err(|e| format!("layer check: {e}"))?;
    check_areas(l, u, &overlay, exact_oracle)?;
    check_fixpoint(grid, l, u, options, &overlay)?;
    Ok(overlay)
}

/// The facade's loop on one layer: feed the splits back as extra splits until none are new.
/// Every pass must keep all splits it was given and pass every check; the loop must settle
/// within a few passes; at the fixpoint the splits are exactly the extras, in order of their
/// projection onto their segments, and one more pass returns an identical layer.
pub fn check_fixpoint(
    grid: &Grid,
    l: &NormalisedSlice,
    u: &NormalisedSlice,
    options: &OverlayOptions,
    first: &LayerOverlay,
) -> Result<(), String> {
    let set = |splits: &[SplitPoint]| -> Vec<(SegmentRef, u64, u64)> {
        let mut v: Vec<_> = splits
            .iter()
            .map(|s| (s.segment, s.position.x.to_bits(), s.position.y.to_bits()))
            .collect();
        v.sort_unstable();
        v
    };
    let mut current = first.clone();
    for pass in 2..=6 {
        let next = overlay_layer(
            l,
            u,
            grid,
            &current.lower_splits,
            &current.upper_splits,
            options,
        )
        .map_err(|e| format!("pass {pass}: {e}"))?;
        check_layer_overlay(l, u, &next).map_err(|e| format!("pass {pass} check: {e}"))?;
        check_areas(l, u, &next, false).map_err(|e| format!("pass {pass}: {e}"))?;
        for (given, got) in [
            (&current.lower_splits, &next.lower_splits),
            (&current.upper_splits, &next.upper_splits),
        ] {
            let got_set = set(got);
            if set(given).iter().any(|s| got_set.binary_search(s).is_err()) {
                return Err(format!("pass {pass} dropped a split it was given"));
            }
        }
        let settled = set(&next.lower_splits) == set(&current.lower_splits)
            && set(&next.upper_splits) == set(&current.upper_splits);
        if settled {
            for (slice, splits) in [(l, &next.lower_splits), (u, &next.upper_splits)] {
                check_projection_order(slice, splits).map_err(|e| format!("pass {pass}: {e}"))?;
            }
            let again = overlay_layer(l, u, grid, &next.lower_splits, &next.upper_splits, options)
                .map_err(|e| format!("pass {}: {e}", pass + 1))?;
            if again != next {
                return Err(format!("pass {} differs from the fixpoint", pass + 1));
            }
            return Ok(());
        }
        current = next;
    }
    Err("the splits did not settle within 6 passes".into())
}

fn check_projection_order(slice: &NormalisedSlice, splits: &[SplitPoint]) -> Result<(), String> {
    for w in splits.windows(2) {
        if w[0].segment == w[1].segment {
            let (a, b) = slice.segment(w[0].segment);
            let t = |p: DVec2| (p - a).dot(b - a);
            if t(w[0].position) > t(w[1].position) {
                return Err(format!("splits on {:?} are out of order", w[0].segment));
            }
        } else if w[0].segment > w[1].segment {
            return Err("splits are not sorted by segment".into());
        }
    }
    Ok(())
}

/// Areas: (1) geo's differences of the refined contours equal ours to 1e-9 relative (exactly
/// what geo computes when it represents our points exactly and meets no new crossing); (2) the
/// identity area(L) − area(U) = falling − rising on the refined contours; (3) geo's differences of
/// the unrefined slices agree to 1e-6 relative (rounding crossings onto the grid moves boundaries
/// by about a grid step).
pub fn check_areas(
    l: &NormalisedSlice,
    u: &NormalisedSlice,
    overlay: &LayerOverlay,
    exact_oracle: bool,
) -> Result<(), String> {
    let scale = l.area().abs().max(u.area().abs());
    let ours_f: f64 = overlay.falling.iter().map(|p| p.area()).sum();
    let ours_r: f64 = overlay.rising.iter().map(|p| p.area()).sum();
    let [rl, ru] = cut_contours(l, u, overlay)?.map(|rings| NormalisedSlice {
        rings,
        ..NormalisedSlice::default()
    });
    let identity = rl.area() - ru.area() - (ours_f - ours_r);
    if identity.abs() > 1e-12 * scale.max(f64::MIN_POSITIVE) {
        return Err(format!(
            "area(L) − area(U) ≠ falling − rising by {identity}"
        ));
    }
    let compare = |tolerance: f64, (falling, rising): (f64, f64), what: &str| {
        let close = |a: f64, b: f64| (a - b).abs() <= tolerance * scale.max(f64::MIN_POSITIVE);
        if close(ours_f, falling) && close(ours_r, rising) {
            Ok(())
        } else {
            Err(format!(
                "areas differ from geo ({what}): falling {ours_f} vs {falling}, rising {ours_r} vs {rising}"
            ))
        }
    };
    if exact_oracle {
        compare(1e-9, oracle_areas(&rl, &ru), "refined contours")?;
    }
    // Without the refinement, geo rounds the crossings itself (and snaps our points onto its own
    // grid of about 2^-29 of the box): each boundary point moves by at most a few of those steps,
    // so the areas agree up to (a few steps) × (total perimeter).
    let (min, max) = bounds(l).into_iter().chain(bounds(u)).fold(
        (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)),
        |(lo, hi), (a, b)| (lo.min(a), hi.max(b)),
    );
    let extent = (max - min).max_element().max(0.0);
    let rounding = 4.0 * extent * 2f64.powi(-29) * (perimeter(l) + perimeter(u));
    compare(
        (rounding / scale.max(f64::MIN_POSITIVE)).max(1e-9),
        oracle_areas(l, u),
        "normalised contours",
    )
}

fn bounds(slice: &NormalisedSlice) -> Option<(DVec2, DVec2)> {
    let mut points = slice.rings.iter().flatten();
    let first = *points.next()?;
    Some(points.fold((first, first), |(lo, hi), p| (lo.min(*p), hi.max(*p))))
}

fn perimeter(slice: &NormalisedSlice) -> f64 {
    slice
        .rings
        .iter()
        .map(|r| {
            (0..r.len())
                .map(|i| (r[(i + 1) % r.len()] - r[i]).length())
                .sum::<f64>()
        })
        .sum()
}

/// Overlays with given extra splits (checked).
pub fn overlay_with(
    layer: &Layer,
    lower_extra: &[SplitPoint],
    upper_extra: &[SplitPoint],
) -> LayerOverlay {
    let overlay = overlay_layer(
        &layer.lower,
        &layer.upper,
        &layer.grid,
        lower_extra,
        upper_extra,
        &OverlayOptions {
            grid_bits: ORACLE_GRID_BITS,
        },
    )
    .unwrap();
    check_layer_overlay(&layer.lower, &layer.upper, &overlay).unwrap();
    overlay
}
