//! Robustness of the `revolve` binary, one test per class of defect and named after it: extreme shapes and
//! flags, inputs that never end, two runs racing for one output, planted symbolic links, failed renames,
//! permissions, long and unusual output names, signals, outputs that would replace an input, error messages a
//! user can act on, and memory limits. Each test runs the built binary in a fresh temporary directory (the
//! harness shared with `tests/cli.rs` and `tests/tolerance.rs`, in `tests/util/mod.rs`).

use std::collections::hash_map::RandomState;
use std::fs;
use std::hash::{BuildHasher, Hasher};
use std::os::unix::process::ExitStatusExt;
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use gltf::json::Value;

mod common;
use common::{BIN, Dir, Run};

// ---------------------------------------------------------------------------------------------------------
// Helpers: random names and `.gltf` pairs (the harness itself is in `tests/util/mod.rs`).

/// 64 random bits (the standard library's per-process random hash keys, mixed with a counter).
fn random_u64() -> u64 {
    static COUNTER: AtomicUsize = AtomicUsize::new(0);
    let mut h = RandomState::new().build_hasher();
    h.write_usize(COUNTER.fetch_add(1, Ordering::Relaxed));
    h.finish()
}

/// The JSON of a `.gltf` file.
fn gltf_json(bytes: &[u8]) -> Value {
    gltf::json::deserialize::from_slice(bytes).expect("the .gltf is JSON")
}

/// Bytes of one element of an accessor: component size times component count.
fn element_bytes(accessor: &Value) -> u64 {
    let component = match accessor["componentType"].as_u64().expect("componentType") {
        5120 | 5121 => 1,
        5122 | 5123 => 2,
        5125 | 5126 => 4,
        other => panic!("component type {other}"),
    };
    let count = match accessor["type"].as_str().expect("type") {
        "SCALAR" => 1,
        "VEC2" => 2,
        "VEC3" => 3,
        "VEC4" | "MAT2" => 4,
        "MAT3" => 9,
        "MAT4" => 16,
        other => panic!("accessor type {other}"),
    };
    component * count
}

/// Checks that a `.gltf` and the `.bin` beside it belong together: the buffer's byte length is the `.bin`'s
/// size, every buffer view lies inside the buffer and every accessor inside its view. Returns the
/// `(POSITION count, index count)` of the one primitive.
fn check_pair(json: &Value, bin_len: u64, what: &str) -> (u64, u64) {
    let buffers = json["buffers"].as_array().expect("buffers");
    assert_eq!(buffers.len(), 1, "{what}: one buffer");
    let buffer_len = buffers[0]["byteLength"].as_u64().expect("byteLength");
    assert_eq!(
        buffer_len, bin_len,
        "{what}: buffers[0].byteLength disagrees with the .bin's size"
    );
    let views = json["bufferViews"].as_array().expect("bufferViews");
    for (i, v) in views.iter().enumerate() {
        let off = v["byteOffset"].as_u64().unwrap_or(0);
        let len = v["byteLength"].as_u64().expect("view byteLength");
        assert!(
            off + len <= buffer_len,
            "{what}: buffer view {i} ({off}+{len}) runs past the buffer ({buffer_len})"
        );
    }
    let accessors = json["accessors"].as_array().expect("accessors");
    for (i, a) in accessors.iter().enumerate() {
        let view = &views[a["bufferView"].as_u64().expect("bufferView") as usize];
        let stride = view["byteStride"]
            .as_u64()
            .unwrap_or_else(|| element_bytes(a));
        let count = a["count"].as_u64().expect("count");
        assert!(count > 0, "{what}: accessor {i} is empty");
        let end = a["byteOffset"].as_u64().unwrap_or(0) + (count - 1) * stride + element_bytes(a);
        let view_len = view["byteLength"].as_u64().unwrap();
        assert!(
            end <= view_len,
            "{what}: accessor {i} ({count} elements) needs {end} bytes of its {view_len}-byte view"
        );
    }
    let prim = &json["meshes"][0]["primitives"][0];
    let count_of = |index: &Value| {
        accessors[index.as_u64().expect("accessor index") as usize]["count"]
            .as_u64()
            .unwrap()
    };
    (
        count_of(&prim["attributes"]["POSITION"]),
        count_of(&prim["indices"]),
    )
}

/// A small valid open profile: a half circle from pole to pole (a closed solid once revolved).
const HALF_CIRCLE: &str = "0 -1\n0.7071 -0.7071\n1 0\n0.7071 0.7071\n0 1\n";

// ---------------------------------------------------------------------------------------------------------
// Tests.

/// Defect: sizes far outside what f32 (or f64 arithmetic on them) can hold, a size ratio finer than f32 can
/// draw, a repeated key, or a point count that overflows a size computation made the binary panic (exit 101) or
/// write garbage. Each must be a clean exit 1 that names the offending value, with no file written.
/// Defect: the GLB container's 4 GiB limit was checked after the mesh was generated, so a `.glb` too large for it
/// took 14 s and 5.5 GB before being refused. It must be refused from the counts alone, before generating: the
/// refusal names the buffers' size and the format's limit (the later check in the writer has another message),
/// and nothing is written.
#[test]
fn glb_too_large_is_refused_before_generating() {
    let d = Dir::new("glb-limit");
    d.run(&[
        "mesh", "@sphere", "--points", "300000", "-s", "1000", "-o", "big.glb",
    ])
    .fails(&[
        "GiB of buffers",
        "more than the output format holds",
        "4.00 GiB",
    ]);
    assert!(d.listing().is_empty(), "{:?}", d.listing());
}

#[test]
fn panics_none_for_extreme_shapes_and_flags() {
    let d = Dir::new("extreme");
    let cases: [(&[&str], &[&str]); 7] = [
        (&["@cone:r=1e-300,h=1"], &["r=1e-300"]),
        (&["@cylinder:r=1e300,h=1"], &["r=1e300"]),
        (&["@sphere:r=1e-300"], &["r=1e-300"]),
        (&["@cone:r=1,h=1e-6"], &["cone:r=1,h=1e-6", "times"]),
        (&["@torus:R=1,R=2"], &["`R`", "twice"]),
        (
            &["@sphere", "--points", "18446744073709551615"],
            &["--points 18446744073709551615"],
        ),
        (
            &["@sphere", "--points", "1000000000"],
            &["--points 1000000000"],
        ),
    ];
    for (extra, needles) in cases {
        for out in ["out.glb", "out.gltf", "out.obj"] {
            let mut args = vec!["mesh"];
            args.extend_from_slice(extra);
            args.extend_from_slice(&["-o", out]);
            d.run(&args).fails(needles);
            let left = d.listing();
            assert!(left.is_empty(), "revolve {args:?} left files: {left:?}");
        }
    }
    // The same shapes through `render` (its own code path to the profile).
    d.run(&["render", "@cylinder:r=1e300,h=1", "-o", "out.png"])
        .fails(&["r=1e300"]);
    d.run(&[
        "render",
        "@sphere",
        "--points",
        "18446744073709551615",
        "-o",
        "out.png",
    ])
    .fails(&["--points 18446744073709551615"]);
    assert!(
        d.listing().is_empty(),
        "render left files: {:?}",
        d.listing()
    );
}

/// Defect: an input that never ends (a character device such as `/dev/zero`, reached through a symbolic link
/// or named directly) was read until memory ran out. It must be refused within seconds, the message saying it
/// is larger than the cap or not a regular file, and no output written.
#[test]
fn inputs_that_never_end_are_refused() {
    let d = Dir::new("never-end");
    std::os::unix::fs::symlink("/dev/zero", d.path("zero.txt")).unwrap();
    std::os::unix::fs::symlink("/dev/zero", d.path("zero.obj")).unwrap();
    std::os::unix::fs::symlink("/dev/zero", d.path("zero.toml")).unwrap();
    let limit = Duration::from_secs(20);
    let refused = |r: &Run| {
        r.fails(&[]);
        assert!(
            r.stderr.contains("larger than") || r.stderr.contains("not a regular file"),
            "revolve {:?}: neither the cap nor a regular file named:\n{}",
            r.args,
            r.stderr
        );
    };
    let start = Instant::now();
    let r = d.run_within(&["mesh", "zero.txt", "-o", "out.glb"], limit);
    refused(&r);
    assert!(r.stderr.contains("zero.txt"), "{}", r.stderr);
    refused(&d.run_within(&["render", "zero.obj", "-o", "out.png"], limit));
    refused(&d.run_within(
        &["render", "@sphere", "--scene", "zero.toml", "-o", "out.png"],
        limit,
    ));
    refused(&d.run_within(
        &["render", "@sphere", "--scene", "/dev/zero", "-o", "out.png"],
        limit,
    ));
    refused(&d.run_within(
        &[
            "compare",
            "@sphere",
            "--scene",
            "/dev/zero",
            "-o",
            "out.png",
        ],
        limit,
    ));
    let elapsed = start.elapsed();
    assert!(
        elapsed < Duration::from_secs(30),
        "refusing endless inputs took {elapsed:?}"
    );
    let left: Vec<String> = d
        .listing()
        .into_iter()
        .filter(|n| !n.starts_with("zero."))
        .collect();
    assert!(left.is_empty(), "files written: {left:?}");
}

/// Defect: two runs writing the same `.gltf` at once interleaved their renames, leaving one run's `.gltf`
/// beside the other's `.bin` (a byte length or accessor past the end of the buffer), or a temporary behind.
/// After every round the pair must be exactly one run's output and consistent in itself.
#[test]
fn same_output_race_leaves_a_consistent_pair() {
    let d = Dir::new("race");
    // Each run's output alone, in its own folder (same file names, so the same buffer URI).
    let solo = |segments: &str| {
        let s = Dir::new("race-solo");
        // The fastest of three runs (the first may load the binary from disk).
        let time = (0..3)
            .map(|_| {
                let start = Instant::now();
                s.run(&["mesh", "@sphere", "-s", segments, "-o", "p.gltf", "-q"])
                    .ok();
                start.elapsed()
            })
            .min()
            .unwrap();
        (time, (s.read("p.gltf"), s.read("p.bin")))
    };
    let ((t8, out8), (t200, out200)) = (solo("8"), solo("200"));
    // Started together, -s 8 always ends first and the renames never meet. So it is started later, by a delay
    // that seeks the point where the two end together: from the difference of their times alone, shortened
    // after a round the -s 8 run won (it ended last) and lengthened after one it lost, with some jitter.
    let lag = t200.saturating_sub(t8);
    let step = lag / 8;
    let mut delay = lag;
    let outputs = [out8, out200];
    assert_ne!(outputs[0].1.len(), outputs[1].1.len());
    let counts: Vec<(u64, u64)> = outputs
        .iter()
        .map(|(g, b)| check_pair(&gltf_json(g), b.len() as u64, "solo"))
        .collect();
    let mut seen = [0usize; 2];
    for round in 0..40 {
        let spawn = |segments: &str| {
            d.command(&["mesh", "@sphere", "-s", segments, "-o", "p.gltf", "-q"])
                .stdout(Stdio::piped())
                .stderr(Stdio::piped())
                .spawn()
                .expect("spawn")
        };
        let b = spawn("200");
        let jitter = step.mul_f64((random_u64() % 1000) as f64 / 1000.0);
        std::thread::sleep((delay + jitter).saturating_sub(step / 2));
        let a = spawn("8");
        for (child, s) in [(a, "8"), (b, "200")] {
            let out = child.wait_with_output().unwrap();
            assert_eq!(
                out.status.code(),
                Some(0),
                "round {round}, -s {s}: {}",
                String::from_utf8_lossy(&out.stderr)
            );
        }
        let (g, b) = (d.read("p.gltf"), d.read("p.bin"));
        let what = format!("round {round}");
        let got = check_pair(&gltf_json(&g), b.len() as u64, &what);
        let which = outputs
            .iter()
            .position(|(og, ob)| *og == g && *ob == b)
            .unwrap_or_else(|| {
                panic!(
                    "{what}: the pair is neither run's output (counts {got:?}, bin {} bytes)",
                    b.len()
                )
            });
        assert_eq!(got, counts[which], "{what}");
        seen[which] += 1;
        delay = if which == 0 {
            delay.saturating_sub(step)
        } else {
            delay + step
        };
        d.assert_no_temporaries(&what);
    }
    eprintln!(
        "race: lag {lag:?}, last delay {delay:?}; the -s 8 run's pair won {} times, -s 200's {}",
        seen[0], seen[1]
    );
}

/// Defect: with predictable temporary names (`.out.glb.tmp-<pid>`), a symbolic link planted at the name was
/// followed and the file it points at overwritten. The names are now unpredictable and created exclusively, so
/// plant 200 links at random names of the current scheme (and of the backup scheme for a `.gltf`'s old `.bin`)
/// pointing at a victim and at a missing file: the victim must keep its bytes, the missing file must not
/// appear, the links must be left alone, and the outputs must be valid.
#[test]
fn planted_symlink_at_a_temporary_name_is_never_followed() {
    let d = Dir::new("planted");
    let victim = b"precious data, not a mesh\n";
    d.write("victim.txt", victim);
    let mut planted = Vec::new();
    for i in 0..200 {
        let ext = if i % 4 == 3 { "old" } else { "tmp" };
        let name = format!(".rv-{:016x}.{ext}", random_u64());
        let target = if i % 10 == 9 {
            d.path("missing.txt")
        } else {
            d.path("victim.txt")
        };
        std::os::unix::fs::symlink(&target, d.path(&name)).unwrap();
        planted.push((name, target));
    }
    for round in 0..5 {
        d.run(&["mesh", "@sphere", "-s", "16", "-o", "out.glb", "-q"])
            .ok();
        let glb = d.read("out.glb");
        assert_eq!(&glb[..4], b"glTF", "round {round}: out.glb is not GLB");
        gltf::Gltf::from_slice(&glb).expect("the gltf crate reads out.glb");
        d.run(&["mesh", "@sphere", "-s", "16", "-o", "out.gltf", "-q"])
            .ok();
        let json = gltf_json(&d.read("out.gltf"));
        check_pair(&json, d.read("out.bin").len() as u64, "out.gltf");
        d.run(&["mesh", "@sphere", "-s", "16", "-o", "out.obj", "-q"])
            .ok();
        assert!(d.read("out.obj").starts_with(b"#") || d.read("out.obj").starts_with(b"v"));
        assert_eq!(
            d.read("victim.txt"),
            victim,
            "round {round}: the victim was written"
        );
        assert!(
            !d.path("missing.txt").exists(),
            "round {round}: a dangling link was followed"
        );
    }
    for (name, target) in &planted {
        let link = fs::read_link(d.path(name))
            .unwrap_or_else(|e| panic!("{name} is no longer a symbolic link: {e}"));
        assert_eq!(&link, target, "{name} was replaced");
    }
    assert_eq!(
        d.temporaries().len(),
        planted.len(),
        "temporaries of revolve's own left"
    );
}

/// Defect: a `.gltf` run whose second rename (the `.gltf`'s) failed left the new `.bin` beside the old `.gltf`;
/// one whose first rename failed left a `.gltf` without its `.bin`, or temporaries. The old files must come
/// back byte for byte (and keep their mode), and nothing new be left.
#[test]
fn failed_gltf_run_keeps_both_old_files() {
    // 1. The `.gltf`'s rename fails because `m.gltf` is now a non-empty folder.
    let d = Dir::new("failed-pair");
    d.run(&["mesh", "@sphere", "-s", "8", "-o", "m.gltf", "-q"])
        .ok();
    d.chmod("m.bin", 0o640);
    let old_bin = d.read("m.bin");
    fs::rename(d.path("m.gltf"), d.path("kept.gltf")).unwrap();
    fs::create_dir(d.path("m.gltf")).unwrap();
    d.write("m.gltf/inside", "x");
    d.run(&["mesh", "@sphere", "-s", "32", "-o", "m.gltf"])
        .fails(&["m.gltf"]);
    assert_eq!(d.read("m.bin"), old_bin, "the old m.bin was not put back");
    assert_eq!(d.mode("m.bin"), 0o640, "the restored m.bin lost its mode");
    assert_eq!(d.read("m.gltf/inside"), b"x");
    d.assert_no_temporaries("failed .gltf rename");
    assert_eq!(
        d.listing(),
        ["kept.gltf", "m.bin", "m.gltf"],
        "files appeared or went"
    );

    // 2. The same with the good pair left in place and `m.gltf` immutable (where `chattr` works: ext4 and
    // similar, as root), so both old files must be byte-identical afterwards.
    let d = Dir::new("failed-pair-immutable");
    d.run(&["mesh", "@sphere", "-s", "8", "-o", "m.gltf", "-q"])
        .ok();
    let (old_gltf, old_bin) = (d.read("m.gltf"), d.read("m.bin"));
    let immutable = Command::new("chattr")
        .arg("+i")
        .arg(d.path("m.gltf"))
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if immutable {
        /// Clears the immutable flag even if an assertion fails, so the folder can be removed.
        struct Mutable(PathBuf);
        impl Drop for Mutable {
            fn drop(&mut self) {
                let _ = Command::new("chattr").arg("-i").arg(&self.0).status();
            }
        }
        let _guard = Mutable(d.path("m.gltf"));
        d.run(&["mesh", "@sphere", "-s", "32", "-o", "m.gltf"])
            .fails(&["m.gltf"]);
        assert_eq!(d.read("m.gltf"), old_gltf);
        assert_eq!(d.read("m.bin"), old_bin, "the old m.bin was not put back");
        check_pair(&gltf_json(&old_gltf), old_bin.len() as u64, "the old pair");
        d.assert_no_temporaries("immutable .gltf");
        assert_eq!(d.listing(), ["m.bin", "m.gltf"]);
    } else {
        eprintln!("chattr +i unavailable here: the immutable-.gltf case is skipped");
    }

    // 3. The `.bin`'s rename (the first) fails because `m.bin` is a folder: no `m.gltf` appears.
    let d = Dir::new("failed-bin");
    fs::create_dir(d.path("m.bin")).unwrap();
    d.run(&["mesh", "@sphere", "-s", "8", "-o", "m.gltf"])
        .fails(&["m.bin"]);
    assert!(
        !d.path("m.gltf").exists(),
        "m.gltf written without its .bin"
    );
    d.assert_no_temporaries("failed .bin rename");
    assert_eq!(d.listing(), ["m.bin"]);
}

/// Defect: a replaced output got the temporary file's mode (0644 under the usual umask) instead of its own, and
/// a read-only output was silently replaced (the rename ignores the target's mode; as root even opening it
/// would). The mode must be kept, and a read-only file refused by revolve's own check and left as it was.
#[test]
fn replaced_output_keeps_its_mode_and_read_only_is_refused() {
    let d = Dir::new("modes");
    for out in ["a.glb", "a.obj", "a.png"] {
        let cmd = if out.ends_with(".png") {
            "render"
        } else {
            "mesh"
        };
        let mut args = vec![cmd, "@sphere", "-s", "8", "-o", out, "-q"];
        if cmd == "render" {
            args.extend_from_slice(&["--width", "32", "--height", "32"]);
        }
        d.run(&args).ok();
        d.chmod(out, 0o600);
        args[3] = "12";
        d.run(&args).ok();
        assert_eq!(d.mode(out), 0o600, "{out}: the mode was not kept");
        d.chmod(out, 0o444);
        let before = d.read(out);
        args[3] = "16";
        d.run(&args).fails(&["read-only", out]);
        assert_eq!(d.read(out), before, "{out}: a read-only file was replaced");
        assert_eq!(d.mode(out), 0o444);
        d.assert_no_temporaries(out);
    }
    // A `.gltf` pair: each file keeps its own mode; a read-only `.bin` refuses the pair and keeps both.
    d.run(&["mesh", "@sphere", "-s", "8", "-o", "p.gltf", "-q"])
        .ok();
    d.chmod("p.gltf", 0o640);
    d.chmod("p.bin", 0o604);
    d.run(&["mesh", "@sphere", "-s", "12", "-o", "p.gltf", "-q"])
        .ok();
    assert_eq!((d.mode("p.gltf"), d.mode("p.bin")), (0o640, 0o604));
    d.chmod("p.bin", 0o444);
    let (g, b) = (d.read("p.gltf"), d.read("p.bin"));
    d.run(&["mesh", "@sphere", "-s", "16", "-o", "p.gltf"])
        .fails(&["read-only", "p.bin"]);
    assert_eq!((d.read("p.gltf"), d.read("p.bin")), (g, b));
    d.assert_no_temporaries("read-only .bin");
}

/// Defect: the temporary name was the target's name plus a suffix, so an output name near the file system's
/// 255-byte limit failed with "File name too long". A 254-byte `.glb` and a 254-byte `.gltf` (whose `.bin` is
/// 253 bytes) must be written.
#[test]
fn long_output_names_work() {
    let d = Dir::new("long");
    let glb = format!("{}.glb", "a".repeat(250));
    assert_eq!(glb.len(), 254);
    d.run(&["mesh", "@sphere", "-s", "8", "-o", &glb, "-q"])
        .ok();
    assert_eq!(&d.read(&glb)[..4], b"glTF");
    let gltf = format!("{}.gltf", "b".repeat(249));
    assert_eq!(gltf.len(), 254);
    d.run(&["mesh", "@sphere", "-s", "8", "-o", &gltf, "-q"])
        .ok();
    let bin = format!("{}.bin", "b".repeat(249));
    let json = gltf_json(&d.read(&gltf));
    assert_eq!(json["buffers"][0]["uri"].as_str(), Some(bin.as_str()));
    check_pair(&json, d.read(&bin).len() as u64, "long .gltf");
    // And a second time, replacing both (the backup of the old `.bin` needs a name too).
    d.run(&["mesh", "@sphere", "-s", "12", "-o", &gltf, "-q"])
        .ok();
    check_pair(
        &gltf_json(&d.read(&gltf)),
        d.read(&bin).len() as u64,
        "long .gltf replaced",
    );
    d.assert_no_temporaries("long names");
    assert_eq!(d.listing().len(), 3);
}

/// Defect: the `.bin` took the `.gltf`'s stem as it was, so `my egg.gltf` referred to `my%20egg.bin`, which
/// several readers do not decode. The `.bin` must be `my_egg.bin` and the URI exactly that.
#[test]
fn bin_names_are_uri_safe() {
    let d = Dir::new("uri");
    d.run(&["mesh", "@sphere", "-s", "8", "-o", "my egg.gltf", "-q"])
        .ok();
    assert_eq!(d.listing(), ["my egg.gltf", "my_egg.bin"]);
    let json = gltf_json(&d.read("my egg.gltf"));
    assert_eq!(json["buffers"][0]["uri"].as_str(), Some("my_egg.bin"));
    check_pair(&json, d.read("my_egg.bin").len() as u64, "my egg.gltf");
    // Other characters a URI would need escaped.
    d.run(&["mesh", "@sphere", "-s", "8", "-o", "é#%?.gltf", "-q"])
        .ok();
    let json = gltf_json(&d.read("é#%?.gltf"));
    let uri = json["buffers"][0]["uri"].as_str().unwrap().to_string();
    assert!(
        uri.bytes()
            .all(|c| c.is_ascii_alphanumeric() || b"-._".contains(&c)),
        "URI {uri:?} needs escaping"
    );
    assert!(d.path(&uri).is_file(), "the .bin {uri} is missing");
}

/// Defect: a run ended by SIGINT, SIGTERM or SIGHUP while writing left its hidden temporary file (hundreds of
/// MB) behind. The signal must end the run with exit code 130 and remove the temporary; no output appears.
///
/// The mesh is smaller than `--points 200000 -s 64` so that a debug build starts writing within the poll's
/// ten seconds (that one took 16 s to generate); it still takes seconds to write.
#[test]
fn signals_leave_no_temporary_files() {
    let mut caught = 0;
    for signal in ["INT", "TERM", "HUP"] {
        let d = Dir::new(&format!("signal-{signal}"));
        let mut child = d
            .command(&[
                "mesh", "@sphere", "--points", "20000", "-s", "64", "-o", "big.obj",
            ])
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("spawn");
        let start = Instant::now();
        let mut appeared = false;
        while start.elapsed() < Duration::from_secs(10) {
            if d.temporaries().iter().any(|n| n.ends_with(".tmp")) {
                appeared = true;
                break;
            }
            if child.try_wait().unwrap().is_some() {
                break;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        if !appeared {
            let _ = child.kill();
            let _ = child.wait();
            eprintln!("SIG{signal}: no temporary file seen before the run ended: skipped");
            continue;
        }
        let status = Command::new("kill")
            .args([&format!("-{signal}"), &child.id().to_string()])
            .status()
            .expect("run kill");
        assert!(status.success(), "kill -{signal} failed");
        let out = child.wait_with_output().unwrap();
        let by_signal = out.status.signal().is_some();
        assert!(
            out.status.code() == Some(130) || by_signal,
            "SIG{signal}: exit status {:?}: {}",
            out.status,
            String::from_utf8_lossy(&out.stderr)
        );
        d.assert_no_temporaries(&format!("SIG{signal}"));
        assert!(!d.path("big.obj").exists(), "SIG{signal}: big.obj written");
        assert!(d.listing().is_empty(), "SIG{signal}: {:?}", d.listing());
        caught += 1;
    }
    assert!(
        caught > 0,
        "no run was caught writing: the signal handling was never tested"
    );
}

/// Defect: an output path naming an input (the scene file for `render` or `compare`, the profile through a
/// symbolic link, the `.bin` a `.gltf` brings along) replaced it. Each must be refused before any work, the
/// input byte-for-byte unchanged.
#[test]
fn inputs_are_never_replaced() {
    let d = Dir::new("inputs");
    let scene = "# a scene in a file named like an image\n[image]\nwidth = 32\nheight = 32\n";
    d.write("scene.png", scene);
    fs::create_dir(d.path("sub")).unwrap();
    // The scene is valid: it renders to another name.
    d.run(&[
        "render",
        "@sphere",
        "--scene",
        "scene.png",
        "-o",
        "ok.png",
        "-q",
    ])
    .ok();
    for cmd in ["render", "compare"] {
        for scene_arg in ["scene.png", "./sub/../scene.png"] {
            d.run(&[cmd, "@sphere", "--scene", scene_arg, "-o", "scene.png"])
                .fails(&["scene.png", "input"]);
            assert_eq!(
                d.read("scene.png"),
                scene.as_bytes(),
                "{cmd} replaced the scene"
            );
        }
    }
    // A profile file named like an image, rendered onto itself.
    d.write("prof.png", HALF_CIRCLE);
    for cmd in ["render", "compare"] {
        d.run(&[cmd, "prof.png", "-o", "prof.png"])
            .fails(&["prof.png", "input"]);
        assert_eq!(d.read("prof.png"), HALF_CIRCLE.as_bytes());
    }
    // The output a symbolic link to the profile.
    d.write("prof.txt", HALF_CIRCLE);
    std::os::unix::fs::symlink("prof.txt", d.path("out.obj")).unwrap();
    d.run(&["mesh", "prof.txt", "-o", "out.obj"])
        .fails(&["out.obj", "input"]);
    assert_eq!(d.read("prof.txt"), HALF_CIRCLE.as_bytes());
    assert!(
        fs::symlink_metadata(d.path("out.obj"))
            .unwrap()
            .file_type()
            .is_symlink(),
        "the link was replaced"
    );
    // The `.bin` of a `.gltf` is the profile.
    d.write("m.bin", HALF_CIRCLE);
    d.run(&["mesh", "m.bin", "-o", "m.gltf"])
        .fails(&["m.bin", "input"]);
    assert_eq!(d.read("m.bin"), HALF_CIRCLE.as_bytes());
    assert!(!d.path("m.gltf").exists());
    d.assert_no_temporaries("inputs");
}

/// Defect: profile errors a user could not act on: a byte-order mark refused as a bad number, a header line or
/// decimal commas reported as "not a number", a coordinate beyond f32 accepted and written as infinity, control
/// characters echoed raw to the terminal, a huge token echoed whole, a number printed with 300 digits. Each
/// must name the file and line and what to change.
#[test]
fn errors_a_user_can_act_on() {
    let d = Dir::new("errors");
    // Accepted: a UTF-8 byte-order mark before the first point.
    d.write("bom.txt", format!("\u{feff}{HALF_CIRCLE}"));
    d.run(&["mesh", "bom.txt", "-o", "bom.glb", "-q"]).ok();
    assert_eq!(&d.read("bom.glb")[..4], b"glTF");
    let long_token = "a".repeat(100_000);
    let cases: Vec<(&str, String, Vec<&str>)> = vec![
        (
            "header.txt",
            format!("x y\n{HALF_CIRCLE}"),
            vec!["header.txt:1", "header", "x y"],
        ),
        (
            "header2.txt",
            format!("radius,height\n{HALF_CIRCLE}"),
            vec!["header2.txt:1", "header", "radius,height"],
        ),
        (
            "comma.txt",
            "0 -1\n0,1 0,2\n1 0\n0 1\n".to_string(),
            vec!["comma.txt:2", "decimal commas", "`0.1 0.2`"],
        ),
        (
            "f32.txt",
            "0 -1\n1 0\n1e39 0.5\n0 1\n".to_string(),
            vec!["f32.txt:3", "1e39", "f32"],
        ),
        (
            "control.txt",
            "0 -1\n1\u{1b}[31m\0 0\n0 1\n".to_string(),
            vec!["control.txt:2", "\\u{1b}", "\\u{0}"],
        ),
        (
            "long.txt",
            format!("0 -1\n{long_token} 0\n0 1\n"),
            vec!["long.txt:2", "not a number", "…"],
        ),
        (
            "huge.txt",
            "0 -1\n-1e300 0\n0 1\n".to_string(),
            vec!["huge.txt:2", "-1e300"],
        ),
        (
            "negative.txt",
            "0 -1\n-1e30 0\n0 1\n".to_string(),
            vec!["negative.txt:2", "x = -1e30", "negative"],
        ),
    ];
    for (name, text, needles) in &cases {
        d.write(name, text);
        let r = d.run(&["mesh", name, "-o", "out.glb"]);
        r.fails(needles);
        assert!(
            !r.stderr.contains('\u{1b}') && !r.stderr.contains('\0'),
            "{name}: raw control characters on stderr: {:?}",
            r.stderr
        );
        assert!(
            r.stderr.len() < 400,
            "{name}: a {}-byte message",
            r.stderr.len()
        );
        assert!(
            !r.stderr.contains("0000000000"),
            "{name}: a number printed in full: {}",
            r.stderr
        );
        assert!(!d.path("out.glb").exists(), "{name}: out.glb written");
    }
    d.assert_no_temporaries("errors");
}

/// Defect: work larger than the process may allocate (its `RLIMIT_AS` here) aborted on the failed allocation
/// ("memory allocation of … bytes failed", exit 134) or was killed, instead of being refused with its size: a
/// mesh, and (fixed with this test) a render's image, whose buffers were allocated unchecked. Each must exit 1
/// naming the GiB it would take, with no file written.
#[test]
fn memory_limit_is_respected_under_rlimit() {
    let d = Dir::new("rlimit");
    // `ulimit -v` is in KiB: 1953125 KiB = 2·10⁹ bytes.
    let limited = |args: &[&str]| {
        let out = Command::new("sh")
            .arg("-c")
            .arg("ulimit -v 1953125 && exec \"$0\" \"$@\"")
            .arg(BIN)
            .args(args)
            .current_dir(d.root())
            .output()
            .expect("run sh");
        Run::new(args, out)
    };
    // 27 GiB: more than most machines have.
    limited(&[
        "mesh", "@sphere", "--points", "2000000", "-s", "256", "-o", "big.glb",
    ])
    .fails(&["GiB"]);
    // 2.5 GiB: within this machine's memory, perhaps, but not within the address-space limit.
    limited(&[
        "mesh", "@sphere", "--points", "200000", "-s", "240", "-o", "big.glb",
    ])
    .fails(&["2.5 GiB"]);
    // A 16384² render: 3 GiB of f32 pixels alone.
    limited(&[
        "render", "@sphere", "--width", "16384", "--height", "16384", "-o", "big.png",
    ])
    .fails(&["16384x16384", "GiB"]);
    // The same size from a scene file.
    d.write("big.toml", "[image]\nwidth = 16384\nheight = 16384\n");
    limited(&["render", "@sphere", "--scene", "big.toml", "-o", "big.png"]).fails(&["GiB"]);
    // A compare layout of three rows of 4096² panels: 12296×12296 pixels, 2.7 GB of buffers.
    limited(&[
        "compare", "@sphere", "--panel", "4096", "-s", "8,16,32", "-o", "big.png",
    ])
    .fails(&["GiB"]);
    assert_eq!(d.listing(), ["big.toml"]);
    // Under the same limit a small render still works: the refusals above are the sizes', not the limit's.
    limited(&[
        "render",
        "@sphere",
        "--width",
        "64",
        "--height",
        "64",
        "-o",
        "small.png",
        "-q",
    ])
    .ok();
    assert!(d.path("small.png").is_file());
}
