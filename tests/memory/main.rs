//! Memory is bounded by a linear function of the input size: the peak heap of one
//! reconstruction, divided by the input's vertex count, stays under a fixed bound on generated
//! stacks of growing size.
//!
//! A binary of its own, because it replaces the global allocator with a counting one
//! (`peak_alloc`) and must run alone: a single test, so no other test allocates while it
//! measures.

use peak_alloc::PeakAlloc;
use strata::{Options, reconstruct};
use strata_tests::generate;

#[global_allocator]
static HEAP: PeakAlloc = PeakAlloc;

/// Bytes of peak heap (above what was live before) per input vertex that a reconstruction may
/// use. Measured: 0.9–1.1 KiB at every size from ~300 to ~12,000 input vertices (the output
/// mesh and report plus the stages' working sets; 2.5–3.9 KiB while every layer's
/// triangulations were kept until the mesh was welded); the bound leaves about three times that.
const BYTES_PER_VERTEX: f64 = 3.0 * 1024.0;
/// The per-vertex peak at the largest size may be at most this many times the one at the
/// smallest: a cost that grows faster than the input would break it within the sizes tried.
const GROWTH: f64 = 2.0;
/// Seeds tried at every size (the worst is kept).
const SEEDS: u64 = 4;

/// Peak heap bytes above the live heap while reconstructing `stack` single-threaded.
fn peak_bytes(stack: &strata::core::ContourStack) -> usize {
    let options = Options {
        threads: Some(1),
        ..Options::default()
    };
    let before = HEAP.current_usage();
    HEAP.reset_peak_usage();
    let result = reconstruct(stack, &options);
    let peak = HEAP.peak_usage().saturating_sub(before);
    drop(result);
    peak
}

#[test]
fn peak_memory_grows_linearly_with_the_input() {
    let mut rows = Vec::new();
    for size in [1usize, 4, 16] {
        let mut worst = 0.0f64;
        let mut vertices_total = 0;
        for seed in 0..SEEDS {
            let (stack, _) = generate::stack(1000 + seed, 2, size);
            let vertices = stack.vertex_count().max(1);
            vertices_total += vertices;
            let per_vertex = peak_bytes(&stack) as f64 / vertices as f64;
            worst = worst.max(per_vertex);
        }
        rows.push((size, vertices_total / SEEDS as usize, worst));
    }
    for (size, vertices, worst) in &rows {
        println!(
            "size {size:>2}: ~{vertices:>6} input vertices, worst {worst:>8.0} heap bytes per vertex"
        );
    }
    for (size, vertices, worst) in &rows {
        assert!(
            *worst < BYTES_PER_VERTEX,
            "size {size} (~{vertices} vertices): {worst:.0} bytes per input vertex > {BYTES_PER_VERTEX}"
        );
    }
    let (first, last) = (rows[0].2, rows[rows.len() - 1].2);
    assert!(
        last < GROWTH * first,
        "bytes per vertex grew from {first:.0} to {last:.0} with the input"
    );
    // The sizes really grow (else the test proves nothing).
    assert!(rows[rows.len() - 1].1 > 10 * rows[0].1, "{rows:?}");
}
