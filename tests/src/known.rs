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
pub const OPEN_BUGS: &[OpenBug] = &[];

/// The open bug whose class `outcome` shows, if any.
pub fn known(outcome: &Outcome) -> Option<&'static OpenBug> {
    let class = outcome.class();
    let details = outcome.details();
    OPEN_BUGS
        .iter()
        .find(|bug| bug.class == class && details.contains(bug.detail))
}
