//! OBJ import on arbitrary bytes: the line check, then tobj and the mesh checks on what it passed (as
//! `fuzz_obj_import` in `tests/fuzz.rs`).

#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;

fuzz_target!(|bytes: &[u8]| {
    let path = Path::new("fuzz.obj");
    if let Ok(text) = revolve::import::check_obj(bytes, path) {
        let _ = revolve::import::read_obj_from(&mut text.as_bytes(), path);
    }
});
