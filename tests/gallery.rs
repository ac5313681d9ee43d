//! Every profile in `profiles/` revolves into a sound mesh with the option sets CI validates (default,
//! `--no-uvs`, `--sweep 90 --caps`) and a few harsher ones; solids come out closed, and the goblet's
//! non-convex cut face is triangulated exactly.

mod common;
use common::gallery_profiles;

use revolve::{Estimator, Profile, RevolveOptions, revolve};

#[test]
fn gallery_has_the_required_objects() {
    let names: Vec<String> = gallery_profiles()
        .iter()
        .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
        .collect();
    for want in [
        "vase",
        "wineglass",
        "goblet",
        "pawn",
        "bowl",
        "bottle",
        "lampshade",
        "torus",
        "sphere",
        "cylinder",
        "bell",
    ] {
        assert!(
            names.iter().any(|n| n == want),
            "profiles/{want}.txt is missing"
        );
    }
}

#[test]
fn every_gallery_profile_is_sound_under_every_option_set() {
    let sets = [
        ("default", RevolveOptions::default()),
        ("no-uvs", RevolveOptions::default().with_uvs(false)),
        (
            "sweep 90 caps",
            RevolveOptions::default().with_sweep(90.0).with_caps(true),
        ),
        (
            "S=3 weighted",
            RevolveOptions::default()
                .with_segments(3)
                .with_estimator(Estimator::Weighted),
        ),
        (
            "forward 200",
            RevolveOptions::default()
                .with_segments(200)
                .with_estimator(Estimator::Forward),
        ),
        (
            "start -30 sweep 300",
            RevolveOptions::default()
                .with_start(-30.0)
                .with_sweep(300.0),
        ),
    ];
    for path in gallery_profiles() {
        let prof = Profile::load(&path).unwrap();
        for (what, o) in &sets {
            let (mesh, rep) =
                revolve(&prof, o).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            let p = mesh.problems(1e-6);
            assert!(p.is_empty(), "{} {what}: {p:?}", path.display());
            assert_eq!(rep.degenerate_dropped, 0, "{} {what}", path.display());
            let open = ["bowl", "lampshade"]
                .iter()
                .any(|n| path.ends_with(format!("{n}.txt")));
            assert_eq!(mesh.closed, !open || o.caps, "{} {what}", path.display());
        }
    }
}
