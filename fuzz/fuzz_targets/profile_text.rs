//! The profile text parser on arbitrary bytes, read as the CLI reads a file (UTF-8, or refused). Errors must
//! name `<input>`; an accepted profile must revolve without panic (as `fuzz_profile_text` in `tests/fuzz.rs`).

#![no_main]

use libfuzzer_sys::fuzz_target;
use revolve::{Profile, RevolveOptions, revolve};

/// Profiles longer than this are cut to their first `MAX_POINTS` points before revolving, so that no single
/// input can take long (the parser itself still sees the whole input).
const MAX_POINTS: usize = 2000;

fuzz_target!(|bytes: &[u8]| {
    let Ok(text) = std::str::from_utf8(bytes) else {
        return;
    };
    match Profile::parse(text) {
        Ok(p) => {
            if p.points().len() > MAX_POINTS {
                if let Ok(cut) = Profile::new(p.points()[..MAX_POINTS].to_vec(), p.is_closed()) {
                    revolve_it(&cut);
                }
            } else {
                revolve_it(&p);
            }
        }
        Err(e) => {
            let message = e.to_string();
            assert!(
                message.starts_with("<input>"),
                "profile error does not name its source: {message}"
            );
        }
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
