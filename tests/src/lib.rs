//! Helpers shared by Strata's workspace integration tests: where the repository is, and the
//! fixtures it ships.

pub mod generate;
pub mod invariants;

use std::path::PathBuf;

/// The repository root (the workspace directory).
pub fn repo_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(PathBuf::from)
        .unwrap_or_default()
}

/// The `fixtures/` directory.
pub fn fixtures_dir() -> PathBuf {
    repo_root().join("fixtures")
}
