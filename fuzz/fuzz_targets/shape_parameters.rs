//! Shape specs (`torus:R=1,r=0.25`): the first byte picks the number of profile points (3..40), the rest is
//! the spec (lossy UTF-8). An accepted shape is sampled and revolved without panic (as `fuzz_shape_parameters`
//! in `tests/fuzz.rs`).

#![no_main]

use libfuzzer_sys::fuzz_target;
use revolve::{Profile, RevolveOptions, Shape, revolve};

fuzz_target!(|bytes: &[u8]| {
    let Some((&first, rest)) = bytes.split_first() else {
        return;
    };
    let points = 3 + usize::from(first) % 37;
    let spec = String::from_utf8_lossy(rest);
    if let Ok(shape) = Shape::parse(&spec) {
        revolve_it(&shape.profile(points));
    }
});

/// Revolves coarsely, as `revolve_it` in `tests/fuzz.rs`: a full turn, and a capped quarter turn.
fn revolve_it(p: &Profile) {
    let _ = revolve(p, &RevolveOptions::default().with_segments(5));
    let _ = revolve(
        p,
        &RevolveOptions::default()
            .with_segments(4)
            .with_sweep(90.0)
            .with_caps(true),
    );
}
