//! Helpers shared by the integration tests; each test crate compiles this module on its own and uses only part
//! of it, hence the `dead_code` allowance.
//!
//! - [`cli`]: the harness of the tests that run the built `revolve` binary (only with the `cli` feature).
//! - Here: the checks and meshes the library tests share.

#![allow(dead_code)]

#[cfg(feature = "cli")]
mod cli;
#[cfg(feature = "cli")]
#[allow(unused_imports)]
pub use cli::*;

/// The signed area of the polygon through `pts` (closed implicitly), positive when counter-clockwise.
pub fn signed_area(pts: &[glam::DVec2]) -> f64 {
    let o = pts[0];
    let mut a = 0.0;
    for i in 1..pts.len().saturating_sub(1) {
        a += (pts[i] - o).perp_dot(pts[i + 1] - o);
    }
    0.5 * a
}
