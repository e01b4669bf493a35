//! Strata's one integration-test binary. Each module is a suite.

mod crate_graph;
mod pipeline;
