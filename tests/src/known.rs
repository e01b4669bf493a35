//! Bugs the torture suite found that are not fixed yet. Each has a minimal fixture in
//! `fixtures/regressions/` and an `#[ignore]`d test in `tests/integration/regressions.rs`; the
//! generated-stack suites tolerate failures of these classes (and count them) so that the
//! normal test suite stays green while the owners fix them, and fail on any other class.
//!
//! When a bug is fixed: remove its entry here and the `#[ignore]` of its test.

use crate::case::Outcome;

/// One open bug.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct OpenBug {
    /// The minimal stack, in `fixtures/regressions/`.
    pub fixture: &'static str,
    /// The failure class ([`Outcome::class`]) it shows.
    pub class: &'static str,
    /// Text its failure details contain (narrower than the class, where one class has
    /// several causes; empty to match the whole class).
    pub detail: &'static str,
    /// The stage believed at fault.
    pub stage: &'static str,
}

/// Every open bug.
pub const OPEN_BUGS: &[OpenBug] = &[
    // Two triangles of a slice pinched at a vertex, with an edge of each on one line through
    // it (and the neighbouring slice continuing that line): with tent caps, the layer's
    // snapping cuts a segment of the lower contour at the pinch vertex, and the overlay gives
    // up with a typed error. Flat caps pass.
    OpenBug {
        fixture: "open/collinear-edges-through-a-pinch-snap-into-a-self-touching-contour-with-tent-caps.json",
        class: "error overlay: snapping made the Lower contour touch itself at [N, N], away from its vertices",
        detail: "",
        stage: "overlay (snapping, with the cap layer's splits)",
    },
    // The same class on the upper contour (seed 3047414, not shrunk yet) is tolerated with it.
    OpenBug {
        fixture: "open/collinear-edges-through-a-pinch-snap-into-a-self-touching-contour-with-tent-caps.json",
        class: "error overlay: snapping made the Upper contour touch itself at [N, N], away from its vertices",
        detail: "",
        stage: "overlay (snapping)",
    },
];

/// The open bug whose class `outcome` shows, if any.
pub fn known(outcome: &Outcome) -> Option<&'static OpenBug> {
    let class = outcome.class();
    let details = outcome.details();
    OPEN_BUGS
        .iter()
        .find(|bug| bug.class == class && details.contains(bug.detail))
}
