//! The lecture's sheets from the command line: `compare --terms` and `compare --vary`, their layouts, their
//! rows and their usage errors (exit 2, naming the key and listing the valid ones).

mod common;

use common::{Dir, gallery, png_size};

/// Width and height of a sheet of `cols` × `rows` 64-pixel panels with three label lines (strip 34 px).
fn sheet(cols: u32, rows: u32) -> (u32, u32) {
    (
        cols * 64 + (cols - 1) * 4,
        rows * (64 + 34) + (rows - 1) * 4,
    )
}

#[test]
fn term_sheet_has_a_panel_per_term_and_a_row_per_mode() {
    let dir = Dir::new("terms");
    let vase = gallery("vase.txt");
    dir.run(&["compare", &vase, "--terms", "--panel", "64", "-o", "t.png"])
        .ok();
    assert_eq!(png_size(dir.read("t.png")), sheet(5, 1));
    dir.run(&[
        "compare",
        &vase,
        "--terms",
        "--shading",
        "all",
        "--panel",
        "64",
        "-o",
        "a.png",
    ])
    .ok();
    assert_eq!(png_size(dir.read("a.png")), sheet(5, 3));
    // Three lights in the default rig: diffuse and specular per light, plus emission, ambient, total.
    dir.run(&[
        "compare",
        &vase,
        "--terms",
        "--per-light",
        "--panel",
        "64",
        "-o",
        "p.png",
    ])
    .ok();
    assert_eq!(png_size(dir.read("p.png")), sheet(2 + 2 * 3 + 1, 1));
}

#[test]
fn sweep_sheet_has_a_column_per_value() {
    let dir = Dir::new("vary");
    let run = dir.run(&[
        "compare",
        "@sphere",
        "--vary",
        "shininess=5,20,80,320",
        "--panel",
        "64",
        "-o",
        "s.png",
    ]);
    run.ok();
    assert!(
        run.line()
            .contains("4 values of shininess x faceted, gouraud, phong"),
        "{}",
        run.line()
    );
    assert_eq!(png_size(dir.read("s.png")), sheet(4, 3));
    dir.run(&[
        "compare",
        "@sphere",
        "--points",
        "9",
        "--vary",
        "estimator=forward,central,weighted,analytic",
        "--shading",
        "phong",
        "--no-times",
        "--panel",
        "64",
        "-o",
        "e.png",
    ])
    .ok();
    assert_eq!(png_size(dir.read("e.png")), sheet(4, 1));
    dir.run(&[
        "compare",
        "@torus",
        "--vary",
        "light.1.position=2:2:2,0:3:0",
        "--panel",
        "64",
        "-o",
        "l.png",
    ])
    .ok();
    dir.run(&[
        "compare",
        "@torus",
        "--vary",
        "segments=6,12,24",
        "--panel",
        "64",
        "-o",
        "g.png",
    ])
    .ok();
    assert_eq!(png_size(dir.read("g.png")), sheet(3, 3));
}

#[test]
fn sweep_and_term_usage_errors_name_the_key() {
    let dir = Dir::new("vary-errors");
    dir.run(&[
        "compare",
        "@sphere",
        "--vary",
        "glossiness=1,2",
        "-o",
        "x.png",
    ])
    .fails_with(
        2,
        &["unknown key `glossiness`", "shininess", "light.N.position"],
    );
    dir.run(&["compare", "@sphere", "--vary", "shininess=a", "-o", "x.png"])
        .fails_with(2, &["shininess: `a` is not a shininess"]);
    dir.run(&[
        "compare",
        "@sphere",
        "--vary",
        "light.9.direction=0:1:0",
        "-o",
        "x.png",
    ])
    .fails(&["light.9: the scene has 3 light(s)"]);
    dir.run(&[
        "compare",
        "@sphere",
        "--terms",
        "--vary",
        "shininess=1",
        "-o",
        "x.png",
    ])
    .fails_with(2, &["cannot be used with"]);
    dir.run(&["compare", "@sphere", "--per-light", "-o", "x.png"])
        .fails_with(2, &["--terms"]);
    dir.run(&["compare", "@sphere", "--shading", "phong", "-o", "x.png"])
        .fails(&["--shading picks the rows of a --terms or --vary sheet"]);
    dir.run(&[
        "compare",
        "@sphere",
        "--terms",
        "--shading",
        "glossy",
        "-o",
        "x.png",
    ])
    .fails(&["--shading", "or all"]);
    dir.assert_no_temporaries("failed sheets");
    assert!(!dir.path("x.png").exists());
}

#[test]
fn scanline_samples_and_wireframe_from_the_cli() {
    let dir = Dir::new("scanline");
    let run = dir.run(&[
        "compare",
        "@sphere",
        "--segments",
        "16,32",
        "--scanline",
        "auto",
        "--panel",
        "96",
        "-o",
        "c.png",
    ]);
    run.ok();
    let svg = String::from_utf8(dir.read("c-scanline.svg")).unwrap();
    assert!(
        svg.starts_with("<svg") || svg.contains("<svg"),
        "not an SVG"
    );
    for mode in ["faceted", "gouraud", "phong"] {
        assert!(svg.contains(mode), "no {mode} curve");
    }
    assert!(svg.contains("16 segments"), "the coarsest row is plotted");
    dir.run(&[
        "compare",
        "@sphere",
        "--scanline",
        "96",
        "--panel",
        "96",
        "-o",
        "d.png",
    ])
    .fails(&["--scanline 96: expected a row from 0 to 95"]);
    assert!(!dir.path("d.png").exists() && !dir.path("d-scanline.svg").exists());

    // Four samples blend the silhouette: more distinct colours than one sample, same size.
    let distinct = |name: &str| {
        let decoder = png::Decoder::new(std::io::Cursor::new(dir.read(name)));
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        reader.next_frame(&mut buf).unwrap();
        let mut set: Vec<&[u8]> = buf.chunks(3).collect();
        set.sort();
        set.dedup();
        set.len()
    };
    for (name, extra) in [
        ("one.png", vec![]),
        ("four.png", vec!["--samples", "4"]),
        ("wire.png", vec!["--wireframe"]),
    ] {
        let mut args = vec![
            "render",
            "@sphere",
            "--shading",
            "faceted",
            "--width",
            "80",
            "--height",
            "80",
            "-o",
            name,
        ];
        args.extend(extra);
        dir.run(&args).ok();
    }
    assert!(
        distinct("four.png") > distinct("one.png") + 20,
        "{} vs {}",
        distinct("four.png"),
        distinct("one.png")
    );
    assert_ne!(dir.read("wire.png"), dir.read("one.png"));
    dir.run(&["render", "@sphere", "--samples", "3", "-o", "x.png"])
        .fails(&["--samples: must be 1, 4, 9 or 16", "got 3"]);
}
