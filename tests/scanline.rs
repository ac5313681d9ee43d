//! Scanline plots: Gouraud's Mach bands measured on a coarse sphere, and the SVG chart's structure.

use revolve::raster::{self, NO_TRIANGLE};
use revolve::scanline::{derivative, highlight_row, plot_svg, scanline, scanline_unrounded};
use revolve::{Image, RevolveOptions, Scene, Shading, Shape, render, revolve};

const SIZE: u32 = 256;

/// `@sphere` with 9 profile points and 16 segments (coarse, so the triangle edges are far apart), framed by the
/// default scene at 256², rendered in Gouraud and Phong; with the visibility ids of the frame.
fn coarse_sphere() -> (Image, Image, Vec<u32>) {
    let p = Shape::parse("sphere").unwrap().profile(9);
    let (mesh, _) = revolve(&p, &RevolveOptions::default().with_segments(16)).unwrap();
    let mut scene = Scene::default();
    (scene.image.width, scene.image.height) = (SIZE, SIZE);
    let (camera, lighting, mut opts) = scene.resolve_mesh(&mesh);
    opts.shading = Shading::Gouraud;
    let (gouraud, _) = render(&mesh, &camera, &lighting, &opts);
    opts.shading = Shading::Phong;
    let (phong, _) = render(&mesh, &camera, &lighting, &opts);
    let ids = raster::visibility(&mesh, &camera, SIZE, SIZE);
    (gouraud, phong, ids)
}

/// Slope jumps `|d[c] − d[c − 1]| = |v[c + 1] − 2 v[c] + v[c − 1]|` of one row's values `v`, at the pixels `c` inside
/// the object (the pixel and its neighbours up to two columns away all show a triangle, so neither the
/// silhouette nor the background counts), split by where they are: `(largest inside a triangle, largest on a
/// triangle edge, column of the largest on an edge)`. Inside means the three pixels of the second difference
/// show one triangle; on an edge, that they do not.
fn slope_jumps(v: &[f64], line: &[u32]) -> (f64, f64, usize) {
    let d = derivative(v);
    let (mut inside, mut edge, mut at) = (0.0f64, 0.0f64, 0);
    for c in 2..line.len() - 2 {
        if line[c - 2..=c + 2].contains(&NO_TRIANGLE) {
            continue;
        }
        let j = (d[c] - d[c - 1]).abs();
        if line[c - 1] == line[c] && line[c] == line[c + 1] {
            inside = inside.max(j);
        } else if j > edge {
            (edge, at) = (j, c);
        }
    }
    (inside, edge, at)
}

fn row_of(ids: &[u32], row: u32) -> &[u32] {
    let w = SIZE as usize;
    &ids[row as usize * w..(row as usize + 1) * w]
}

/// The mechanism of Gouraud's Mach bands, over every row of the sphere: its intensity is linear inside each
/// triangle, so its slope changes only where a row crosses a triangle edge. Before rounding, Gouraud's largest
/// slope jump on an edge is many times its largest inside a triangle (measured 13.5× at 256²); Phong's slope
/// changes follow the smooth surface and its highlights, not the mesh (measured 0.9×). In 8-bit levels,
/// Gouraud's second differences inside triangles stay within the rounding's bound of 2 levels (a rounded linear
/// ramp can do no worse), and every larger one is on an edge.
#[test]
fn gouraud_slope_changes_sit_on_triangle_edges() {
    let (gouraud, phong, ids) = coarse_sphere();
    let (mut g, mut p, mut g8) = ([0.0f64; 2], [0.0f64; 2], [0.0f64; 2]);
    for row in 0..SIZE {
        let line = row_of(&ids, row);
        for (acc, v) in [
            (&mut g, scanline_unrounded(&gouraud, row, false)),
            (&mut p, scanline_unrounded(&phong, row, false)),
            (&mut g8, scanline(&gouraud, row, false)),
        ] {
            let (inside, edge, _) = slope_jumps(&v, line);
            acc[0] = acc[0].max(inside);
            acc[1] = acc[1].max(edge);
        }
    }
    println!(
        "largest slope jump inside triangles / on edges, unrounded: Gouraud {:.3} / {:.3} ({:.1}x), Phong {:.3} / \
         {:.3} ({:.1}x); 8-bit Gouraud {:.2} / {:.2}",
        g[0],
        g[1],
        g[1] / g[0],
        p[0],
        p[1],
        p[1] / p[0],
        g8[0],
        g8[1]
    );
    assert!(g[1] >= 5.0 * g[0], "Gouraud: {g:?}");
    assert!(
        p[1] < 2.0 * p[0],
        "Phong's slope changes are not the mesh's: {p:?}"
    );
    assert!(g8[0] <= 2.0, "8-bit Gouraud inside triangles: {}", g8[0]);
    assert!(g8[1] > 2.0, "8-bit Gouraud on edges: {}", g8[1]);
}

/// The measure, along the row through Phong's highlight: the largest slope jump inside the object,
/// Gouraud against Phong. Printed, and not asserted as a ratio: measured on 8-bit levels it is 1.86 at 256²
/// (Gouraud 1.86, Phong 1.00, both near the rounding's own ±1 flicker), and before rounding 3.11 here but
/// anywhere from 0.4 to 3.1 between 128² and 512² (Phong's highlight curves sharply too), so "several times" is
/// not a property of the shading. What holds is where Gouraud's largest jump is: on a triangle edge, and many
/// times any inside a triangle on the same row.
#[test]
fn highlight_row_slope_jumps_gouraud_against_phong() {
    let (gouraud, phong, ids) = coarse_sphere();
    let row = highlight_row(&phong);
    let line = row_of(&ids, row);
    let inside = line.iter().filter(|&&id| id != NO_TRIANGLE).count();
    assert!(
        inside > SIZE as usize / 2,
        "row {row} crosses the sphere: {inside} pixels"
    );
    let mut ratios = Vec::new();
    for (label, f) in [
        ("8-bit", scanline as fn(&Image, u32, bool) -> Vec<f64>),
        ("unrounded", scanline_unrounded),
    ] {
        let (gi, ge, at) = slope_jumps(&f(&gouraud, row, false), line);
        let (pi, pe, _) = slope_jumps(&f(&phong, row, false), line);
        let (jg, jp) = (gi.max(ge), pi.max(pe));
        let ratio = jg / jp.max(1e-9);
        println!(
            "row {row}, {label}: largest slope jump Gouraud {jg:.2} (on an edge at x = {at}; {gi:.2} inside \
             triangles), Phong {jp:.2}: ratio {ratio:.2}"
        );
        assert!(
            ge > gi,
            "{label}: Gouraud's largest jump is on an edge ({ge} against {gi})"
        );
        ratios.push(ratio);
        if label == "unrounded" {
            assert!(ge >= 5.0 * gi, "unrounded Gouraud: edge {ge}, inside {gi}");
        }
    }
    assert!(ratios.iter().all(|r| r.is_finite() && *r > 0.0));
}

/// The chart is SVG with two stacked panels: each curve drawn as one line in each (plus one legend sample per
/// curve and panel), its name in both legends, the axis descriptions present.
#[test]
fn plot_svg_draws_one_line_per_curve_and_panel_with_a_legend() {
    let (gouraud, phong, _) = coarse_sphere();
    let row = highlight_row(&phong);
    let curves = [
        ("gouraud", scanline(&gouraud, row, false)),
        ("phong", scanline(&phong, row, false)),
    ];
    let svg = plot_svg(&curves, row, "@sphere, 16 segments").unwrap();
    assert!(svg.contains("<svg") && svg.trim_end().ends_with("</svg>"));
    // Lines are polylines in the curve's colour (the accuracy chart's: Gouraud red, Phong green): in each
    // panel one for the curve, with a point per column (per difference below), and one legend sample.
    for (name, color) in [("gouraud", "#D62728"), ("phong", "#2CA02C")] {
        let lines: Vec<&str> = svg
            .split("<polyline")
            .skip(1)
            .filter(|l| {
                l.to_ascii_uppercase()
                    .contains(&format!("STROKE=\"{color}\""))
            })
            .collect();
        assert_eq!(lines.len(), 4, "{name}: {} polylines", lines.len());
        let mut points: Vec<usize> = lines
            .iter()
            .map(|l| {
                let p = l.split("points=\"").nth(1).unwrap();
                p[..p.find('"').unwrap()].split_whitespace().count()
            })
            .collect();
        points.sort();
        assert_eq!(points, [2, 2, SIZE as usize - 1, SIZE as usize], "{name}");
        let legend = svg.lines().filter(|l| l.trim() == name).count();
        assert_eq!(legend, 2, "{name} in both legends");
    }
    for text in [
        "x, pixel column",
        "8-bit luma",
        "luma step per pixel",
        &format!("(row {row})"),
    ] {
        assert!(svg.contains(text), "{text:?} missing");
    }
}

/// Empty curves, NaN and infinities, no curves at all: no panic, valid SVG, no non-finite coordinate in it;
/// a NaN breaks a curve into separate lines.
#[test]
fn plot_svg_survives_empty_and_non_finite_input() {
    let curves = [
        ("empty", Vec::new()),
        ("all nan", vec![f64::NAN; 10]),
        (
            "gappy",
            vec![1.0, 2.0, f64::NAN, 4.0, 5.0, f64::INFINITY, 7.0, 8.0],
        ),
        ("single", vec![3.0]),
    ];
    let svg = plot_svg(&curves, 7, "odd <input> & more").unwrap();
    assert!(!svg.contains("<input>"), "the title is escaped");
    assert!(svg.contains("<svg"));
    for name in ["empty", "all nan", "gappy", "single"] {
        assert!(svg.contains(name), "{name} in the legend");
    }
    for bad in ["NaN", "inf"] {
        assert!(!svg.contains(bad), "{bad} reached the SVG");
    }
    assert!(plot_svg(&[], 0, "nothing").unwrap().contains("<svg"));
    assert!(
        plot_svg(&[("flat", vec![5.0; 100])], 0, "flat")
            .unwrap()
            .contains("flat")
    );
    // Huge values (far outside 0 ..= 255, from curves built by hand) are drawn clamped: no panic in the
    // plotting backend's coordinate mapping or axis labels.
    for v in [1e7, 1e20, 1e300, f64::MAX] {
        let svg = plot_svg(&[("huge", vec![0.0, v, -v, 0.0, v])], 0, "huge")
            .unwrap_or_else(|e| panic!("{v}: {e}"));
        assert!(svg.contains("huge") && svg.contains("clipped"), "{v}");
    }
    // Along a row outside the image the scanline is empty, and so is its derivative.
    let img = Image::filled(4, 4, [0.5; 3]);
    assert!(scanline(&img, 4, false).is_empty());
    assert!(derivative(&scanline(&img, 99, true)).is_empty());
}
