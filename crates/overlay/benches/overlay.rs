//! Throughput of one layer overlay: two wavy circles, slightly offset and with different wave
//! counts so that they cross about every ten vertices, at 1k, 10k, 100k and 1M input vertices
//! (both slices together). Normalisation is timed separately on one slice, and i_overlay's plain
//! integer difference of the same two rings (no provenance, no second region set, no walls) as the
//! engine's floor, under each of its solver strategies (the layer overlay uses `Auto`).

use std::f64::consts::TAU;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use strata_core::{ContourObject, DVec2, Grid, NormalisedSlice, Ring, Slice};
use strata_overlay::{OverlayOptions, choose_grid, normalise_slice, overlay_layer};

/// A circle of radius 1 with `waves` sinusoidal waves of amplitude `2 / waves` (so the shape
/// keeps its proportions at every size), shifted by `dx`.
fn wavy(n: usize, waves: f64, phase: f64, dx: f64) -> Ring {
    let amplitude = 2.0 / waves;
    Ring::new(
        (0..n)
            .map(|i| {
                let t = i as f64 / n as f64 * TAU;
                let r = 1.0 + amplitude * (waves * t + phase).sin();
                DVec2::new(r * t.cos() + dx, r * t.sin())
            })
            .collect(),
    )
}

fn pair(total: usize) -> (Grid, Slice, Slice) {
    let n = total / 2;
    let waves = (n / 10) as f64;
    let lower = Slice {
        z: 0.0,
        rings: vec![wavy(n, waves, 0.0, 0.0)],
    };
    let upper = Slice {
        z: 1.0,
        rings: vec![wavy(n, waves + 3.0, 1.0, 1.0 / waves)],
    };
    let object = ContourObject {
        name: "bench".into(),
        slices: vec![lower.clone(), upper.clone()],
    };
    let grid = choose_grid(&object, &OverlayOptions::default()).expect("finite input");
    (grid, lower, upper)
}

fn normalised(total: usize) -> (Grid, NormalisedSlice, NormalisedSlice) {
    let (grid, lower, upper) = pair(total);
    let options = OverlayOptions::default();
    let l = normalise_slice(&lower, &grid, &options).expect("valid input");
    let u = normalise_slice(&upper, &grid, &options).expect("valid input");
    (grid, l, u)
}

fn layer(c: &mut Criterion) {
    let options = OverlayOptions::default();
    let mut group = c.benchmark_group("overlay_layer");
    for total in [1_000, 10_000, 100_000, 1_000_000] {
        let (grid, l, u) = normalised(total);
        group.throughput(Throughput::Elements(
            (l.vertex_count() + u.vertex_count()) as u64,
        ));
        if total >= 100_000 {
            group.sample_size(10);
        }
        group.bench_with_input(BenchmarkId::from_parameter(total), &total, |b, _| {
            b.iter(|| overlay_layer(&l, &u, &grid, &[], &[], &options).expect("overlay"))
        });
    }
    group.finish();
}

fn normalise(c: &mut Criterion) {
    let options = OverlayOptions::default();
    let mut group = c.benchmark_group("normalise_slice");
    group.sample_size(10);
    for total in [100_000, 1_000_000] {
        let (grid, lower, _) = pair(total * 2);
        group.throughput(Throughput::Elements(total as u64));
        group.bench_with_input(BenchmarkId::from_parameter(total), &total, |b, _| {
            b.iter(|| normalise_slice(&lower, &grid, &options).expect("normalise"))
        });
    }
    group.finish();
}

fn engine_floor(c: &mut Criterion) {
    use i_overlay::core::fill_rule::FillRule;
    use i_overlay::core::overlay::{Overlay, ShapeType};
    use i_overlay::core::overlay_rule::OverlayRule;
    use i_overlay::core::solver::{Precision, Solver, Strategy};
    use i_overlay::i_float::int::point::IntPoint;

    let mut group = c.benchmark_group("i_overlay_difference");
    for total in [100_000, 1_000_000] {
        let (grid, l, u) = normalised(total);
        let ints = |slice: &NormalisedSlice| -> Vec<IntPoint<i32>> {
            slice.rings[0]
                .iter()
                .map(|p| {
                    let [x, y] = grid.snap(*p);
                    IntPoint::new(x as i32, y as i32)
                })
                .collect()
        };
        let (a, b) = (ints(&l), ints(&u));
        group.throughput(Throughput::Elements((a.len() + b.len()) as u64));
        group.sample_size(10);
        for (name, strategy) in [
            ("auto", Strategy::Auto),
            ("list", Strategy::List),
            ("tree", Strategy::Tree),
            ("frag", Strategy::Frag),
        ] {
            group.bench_with_input(BenchmarkId::new(name, total), &total, |bench, _| {
                bench.iter(|| {
                    let solver = Solver {
                        strategy,
                        precision: Precision::HIGH,
                        multithreading: None,
                    };
                    let mut overlay =
                        Overlay::new_custom(a.len() + b.len(), Default::default(), solver);
                    overlay.add_contour(&a, ShapeType::Subject);
                    overlay.add_contour(&b, ShapeType::Clip);
                    overlay.overlay(OverlayRule::Difference, FillRule::EvenOdd)
                })
            });
        }
    }
    group.finish();
}

criterion_group!(benches, layer, normalise, engine_floor);
criterion_main!(benches);
