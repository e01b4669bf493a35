//! # strata-lift
//!
//! Steps 4–5 of the pipeline: give every triangulation vertex its height, duplicate junctions,
//! build walls and caps, and weld the layers of one object into a single closed mesh by source
//! identity (slice, contour point, Steiner point), never by distance.
//!
//! **Owns:** heights, welding, orientation of the output. **Must not know:** how overlays or
//! triangulations are computed (it receives `strata-core` types), files, threads.
#![cfg_attr(not(test), warn(clippy::unwrap_used))]
