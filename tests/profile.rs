//! The profile text format and validation: every error names the source, the line and the offending
//! text; preparation merges, snaps and orients as SPEC §2–3 says.

mod common;

use glam::DVec2;
use revolve::{Profile, ProfileError, Shape, ShapeError, UnknownName};

#[test]
fn parses_spaces_tabs_commas_comments_and_closed() {
    let p = Profile::parse("# vase\n\n0 0\n1\t0.5  # trailing\n 2, 1\n3,2\nclosed\n").unwrap();
    assert_eq!(
        p.points(),
        &[
            DVec2::new(0.0, 0.0),
            DVec2::new(1.0, 0.5),
            DVec2::new(2.0, 1.0),
            DVec2::new(3.0, 2.0)
        ]
    );
    assert!(p.is_closed());
    assert!(!Profile::parse("0 0\n1 1\n").unwrap().is_closed());
    assert_eq!(
        Profile::parse("1e-3 -2.5E2\n1 1").unwrap().points()[0],
        DVec2::new(1e-3, -250.0)
    );
}

fn err(text: &str) -> String {
    Profile::parse_named(text, "f.txt").unwrap_err().to_string()
}

#[test]
fn errors_name_file_line_and_text() {
    assert_eq!(err("0 0\n1 abc\n"), "f.txt:2: `abc` is not a number");
    assert_eq!(
        err("0 0\n\n1 2 3\n"),
        "f.txt:3: expected `x y` (two numbers) or `closed`, found `1 2 3`"
    );
    assert_eq!(
        err("0 0\n1,\n"),
        "f.txt:2: expected `x y` (two numbers) or `closed`, found `1,`"
    );
    assert_eq!(
        err("0 0\n1, 2, 3\n"),
        "f.txt:2: expected `x y` (two numbers) or `closed`, found `1, 2, 3`"
    );
    assert_eq!(err("0 0\nNaN 1\n"), "f.txt:2: NaN is not a finite number");
    assert_eq!(err("0 0\n1 inf\n"), "f.txt:2: inf is not a finite number");
    assert!(
        err("0 0\n# c\n-0.5 1\n")
            .starts_with("f.txt:3: x = -0.5 is negative: the profile crosses the axis")
    );
    assert_eq!(
        err("closed\n0 0\nclosed\n"),
        "f.txt:3: `closed` given twice"
    );
    assert_eq!(
        err("1 1\n"),
        "f.txt: an open profile needs at least 2 distinct points, found 1"
    );
    assert_eq!(
        err("1 1\n1 1\n1 1\n"),
        "f.txt: an open profile needs at least 2 distinct points, found 1"
    );
    assert_eq!(
        err("closed\n1 1\n2 2\n1 1\n"),
        "f.txt: a closed profile needs at least 3 distinct points, found 2"
    );
    assert_eq!(
        err(""),
        "f.txt: an open profile needs at least 2 distinct points, found 0"
    );
}

#[test]
fn load_names_missing_file() {
    let e = Profile::load(std::path::Path::new("/nonexistent/x.txt")).unwrap_err();
    assert!(matches!(e, ProfileError::Io { .. }));
    assert!(
        e.to_string().starts_with("/nonexistent/x.txt: cannot read"),
        "{e}"
    );
}

#[test]
fn negative_zero_is_on_the_axis() {
    let p = Profile::parse("-0 0\n1 1\n").unwrap();
    assert_eq!(p.points()[0].x.to_bits(), 0.0f64.to_bits());
}

#[test]
fn near_duplicates_are_merged_and_counted() {
    let p = Profile::parse("0 0\n1 0\n1 1e-9\n1 1\n1 1\n0 2\n").unwrap();
    let prep = p.prepare(1e-7, false).unwrap();
    assert_eq!(prep.merged, 2);
    assert_eq!(prep.points.len(), 4);
}

#[test]
fn points_next_to_the_axis_snap_onto_it_and_poles_win_merges() {
    let p = Profile::parse("1e-300 0\n1 0.5\n0 1\n").unwrap();
    let prep = p.prepare(1e-7, false).unwrap();
    assert_eq!(prep.snapped, 1);
    assert_eq!(prep.points[0], DVec2::new(0.0, 0.0));
    // A near-duplicate pair at the end keeps the point on the axis.
    let p = Profile::parse("0 0\n1 0.5\n1e-9 1\n0 1\n").unwrap();
    let prep = p.prepare(1e-7, false).unwrap();
    assert_eq!(*prep.points.last().unwrap(), DVec2::new(0.0, 1.0));
}

#[test]
fn clockwise_solids_and_closed_profiles_are_reversed() {
    let cw = Profile::parse("0 1\n1 0.5\n0 0\n")
        .unwrap()
        .prepare(1e-7, false)
        .unwrap();
    assert!(cw.reversed && cw.solid);
    assert_eq!(cw.points[0], DVec2::new(0.0, 0.0));
    let ccw = Profile::parse("0 0\n1 0.5\n0 1\n")
        .unwrap()
        .prepare(1e-7, false)
        .unwrap();
    assert!(!ccw.reversed);
    let closed_cw = Profile::parse("closed\n2 0\n1.5 -0.5\n1 0\n1.5 0.5\n")
        .unwrap()
        .prepare(1e-7, false)
        .unwrap();
    assert!(closed_cw.reversed);
    assert_eq!(
        closed_cw.points[0],
        DVec2::new(2.0, 0.0),
        "a reversed closed profile keeps its first point"
    );
    assert!(common::signed_area(&closed_cw.points) > 0.0);
}

#[test]
fn closed_profile_along_the_axis_is_opened_into_a_solid() {
    let p = Profile::parse("closed\n0 -1\n1 0\n0 1\n")
        .unwrap()
        .prepare(1e-7, false)
        .unwrap();
    assert!(p.opened && p.solid && !p.closed);
    assert_eq!(
        p.points,
        vec![
            DVec2::new(0.0, -1.0),
            DVec2::new(1.0, 0.0),
            DVec2::new(0.0, 1.0)
        ]
    );
    let twice = Profile::parse("closed\n0 0\n0 1\n1 1\n0 2\n0 3\n2 1.5\n")
        .unwrap()
        .prepare(1e-7, false);
    assert!(matches!(
        twice,
        Err(ProfileError::AlongAxisTwice { count: 2, .. })
    ));
}

#[test]
fn shapes_parse_with_parameters_and_reject_nonsense() {
    assert_eq!(
        Shape::parse("torus:R=2,r=0.5").unwrap(),
        Shape::Torus {
            major: 2.0,
            minor: 0.5
        }
    );
    assert_eq!(
        Shape::parse("sphere").unwrap(),
        Shape::Sphere { radius: 1.0 }
    );
    let err = |spec: &str| Shape::parse(spec).unwrap_err();
    assert!(matches!(
        err("cube"),
        ShapeError::Unknown(UnknownName { ref name, .. }) if name == "cube"
    ));
    assert!(err("cube").to_string().contains("unknown shape `cube`"));
    assert_eq!(
        err("sphere:q=1"),
        ShapeError::NotAParameter {
            key: "q".into(),
            shape: "sphere".into()
        }
    );
    assert!(
        err("sphere:q=1")
            .to_string()
            .contains("`q` is not a parameter")
    );
    assert!(matches!(err("sphere:r=-1"), ShapeError::NotPositive { .. }));
    assert!(err("sphere:r=-1").to_string().contains("positive"));
    assert!(err("torus:R=1,r=2").to_string().contains("r < R"));
}

#[test]
fn analytic_shapes_have_exact_poles_and_unit_circle_points() {
    let p = Shape::Sphere { radius: 2.0 }.profile(7);
    let pts = p.points();
    assert_eq!(pts[0], DVec2::new(0.0, -2.0));
    assert_eq!(pts[6], DVec2::new(0.0, 2.0));
    for q in pts {
        assert!((q.length() - 2.0).abs() < 1e-14);
    }
    // Derivatives are tangent to the circle.
    for (q, [d, _]) in pts.iter().zip(p.derivatives().unwrap()) {
        assert!(q.dot(*d).abs() < 1e-12);
    }
    // The cylinder keeps its corners exactly and has one-sided derivatives there.
    let c = Shape::Cylinder {
        radius: 0.5,
        height: 1.0,
    }
    .profile(10);
    let k = c
        .points()
        .iter()
        .position(|q| *q == DVec2::new(0.5, 0.0))
        .unwrap();
    assert_eq!(c.derivatives().unwrap()[k], [DVec2::X, DVec2::Y]);
}

#[test]
fn profiles_built_in_code_are_validated() {
    assert!(matches!(
        Profile::new(vec![DVec2::new(f64::NAN, 0.0), DVec2::ONE], false),
        Err(ProfileError::NotFinite { .. })
    ));
    let e = Profile::new(vec![DVec2::new(0.0, 0.0), DVec2::new(-1.0, 1.0)], false).unwrap_err();
    assert!(
        e.to_string().starts_with("<profile>:2: x = -1 is negative"),
        "{e}"
    );
}

#[test]
fn shape_point_counts_have_one_range() {
    assert_eq!(Shape::check_points(Shape::MIN_POINTS), Ok(3));
    assert_eq!(Shape::check_points(Shape::MAX_POINTS), Ok(1 << 24));
    assert_eq!(Shape::check_points(2), Err(ShapeError::Points(2)));
    let e = Shape::check_points(Shape::MAX_POINTS + 1)
        .unwrap_err()
        .to_string();
    assert!(e.contains("expected 3 to 16777216"), "{e}");
}
