//! Shared helpers of the overlay tests: building slices, running a layer end to end with every
//! check, and geo's BooleanOps as the independent area oracle.
#![allow(dead_code)]

use geo::{Area, BooleanOps, Coord, LineString, MultiPolygon, Polygon};
use strata_core::{
    ContourObject, DVec2, Grid, LayerOverlay, NormalisedSlice, Ring, Slice, SplitPoint,
};
use strata_overlay::{
    OverlayOptions, check_layer_overlay, check_normalised_slice, choose_grid, normalise_slice,
    overlay_layer,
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

pub fn close(a: f64, b: f64, scale: f64) -> bool {
    (a - b).abs() <= 1e-9 * scale.max(f64::MIN_POSITIVE)
}

/// Normalises both slices on one grid, overlays them and runs every check: slice validity, the
/// layer contract, areas against geo, the fixpoint of the extra splits.
pub fn run(lower: &[Vec<[f64; 2]>], upper: &[Vec<[f64; 2]>]) -> Layer {
    try_run(lower, upper).unwrap_or_else(|e| panic!("{e}\nlower {lower:?}\nupper {upper:?}"))
}

pub fn try_run(lower: &[Vec<[f64; 2]>], upper: &[Vec<[f64; 2]>]) -> Result<Layer, String> {
    let options = OverlayOptions::default();
    let object = ContourObject {
        name: "test".into(),
        slices: vec![slice(0.0, lower), slice(1.0, upper)],
    };
    let grid = choose_grid(&object, &options).map_err(|e| e.to_string())?;
    let l = normalise_slice(&object.slices[0], &grid, &options).map_err(|e| e.to_string())?;
    let u = normalise_slice(&object.slices[1], &grid, &options).map_err(|e| e.to_string())?;
    check_normalised_slice(&l).map_err(|e| format!("lower normalised: {e}"))?;
    check_normalised_slice(&u).map_err(|e| format!("upper normalised: {e}"))?;
    let layer = check_pair(&grid, &l, &u)?;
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
) -> Result<LayerOverlay, String> {
    let options = OverlayOptions::default();
    let overlay = overlay_layer(l, u, grid, &[], &[], &options).map_err(|e| e.to_string())?;
    check_layer_overlay(l, u, &overlay).map_err(|e| format!("layer check: {e}"))?;
    check_areas(l, u, &overlay)?;
    // Fixpoint: feeding the splits back returns the same splits (and the same layer).
    let again = overlay_layer(
        l,
        u,
        grid,
        &overlay.lower_splits,
        &overlay.upper_splits,
        &options,
    )
    .map_err(|e| format!("second pass: {e}"))?;
    check_layer_overlay(l, u, &again).map_err(|e| format!("second pass check: {e}"))?;
    if again.lower_splits != overlay.lower_splits || again.upper_splits != overlay.upper_splits {
        return Err(format!(
            "splits are not a fixpoint: {:?} / {:?} then {:?} / {:?}",
            overlay.lower_splits, overlay.upper_splits, again.lower_splits, again.upper_splits
        ));
    }
    if again != overlay {
        return Err("the second pass with its own splits gave another layer".into());
    }
    Ok(overlay)
}

pub fn check_areas(
    l: &NormalisedSlice,
    u: &NormalisedSlice,
    overlay: &LayerOverlay,
) -> Result<(), String> {
    let (falling, rising) = oracle_areas(l, u);
    let scale = l.area().abs().max(u.area().abs());
    let ours_f: f64 = overlay.falling.iter().map(|p| p.area()).sum();
    let ours_r: f64 = overlay.rising.iter().map(|p| p.area()).sum();
    if !close(ours_f, falling, scale) || !close(ours_r, rising, scale) {
        return Err(format!(
            "areas differ from geo: falling {ours_f} vs {falling}, rising {ours_r} vs {rising}"
        ));
    }
    // And exactly by the slices: |L| − |R∩L|... the signed identity area(L) − area(U) =
    // falling − rising holds for any correct overlay.
    let identity = l.area() - u.area() - (ours_f - ours_r);
    if identity.abs() > 1e-9 * scale.max(f64::MIN_POSITIVE) {
        return Err(format!(
            "area(L) − area(U) ≠ falling − rising by {identity}"
        ));
    }
    Ok(())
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
        &OverlayOptions::default(),
    )
    .unwrap();
    check_layer_overlay(&layer.lower, &layer.upper, &overlay).unwrap();
    overlay
}
