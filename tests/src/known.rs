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
    // A star-shaped contour 0.05 across at a UTM offset (833978, 9999123) crossing itself,
    // under a similar one (torture seed 3040086; 3019968 and 3043886 fail so too): rerouting
    // through the vertices near the conflict does not separate the two pieces snapping pulls
    // onto one grid point.
    OpenBug {
        fixture: "open/tiny-self-crossing-contour-at-a-utm-offset-snaps-into-a-self-touching-contour.json",
        class: "error overlay: snapping made the Lower contour touch itself at [N, N], away from its vertices",
        detail: "",
        stage: "overlay (snapping)",
    },
    // The same on the upper contour: a triangle under a quadrilateral (torture seed 3047414).
    OpenBug {
        fixture: "open/triangle-under-a-quad-snaps-into-a-self-touching-upper-contour.json",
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
