//! The study's files: `results.csv` (one row per case), `summary.md` (what each accuracy costs), the error
//! heat maps, and the chart ([`super::error_vs_time_svg`]); every file written atomically.

use std::fmt::Write as _;
use std::fs;
use std::io::{self, Write};
use std::path::Path;

use super::{CaseResult, Heatmap, Study, StudyScene};
use crate::image::{Image, srgb_decode};
use crate::output::write_atomic;
use crate::raster::Shading;
use crate::tangent::Estimator;
use crate::text::draw_text;

/// The columns of `results.csv`, in order.
pub const CSV_COLUMNS: [&str; 16] = [
    "shape",
    "scene",
    "mode",
    "estimator",
    "segments",
    "points",
    "triangles",
    "mesh_ms",
    "render_ms",
    "rmse",
    "max",
    "p99",
    "silhouette_px",
    "highlight_error",
    "normal_error_deg",
    "chord_error",
];

/// Writes the study's rows as CSV: the [`CSV_COLUMNS`] header, then one line per case. Image errors are in 8-bit
/// sRGB steps, `normal_error_deg` is the largest vertex-normal angle, `chord_error` in the shape's units.
pub fn write_csv(study: &Study, w: &mut dyn Write) -> io::Result<()> {
    writeln!(w, "{}", CSV_COLUMNS.join(","))?;
    for r in &study.rows {
        writeln!(
            w,
            "{},{},{},{},{},{},{},{:.4},{:.4},{:.4},{},{},{},{},{:.3e},{:.3e}",
            r.shape,
            r.scene.name(),
            r.mode.name(),
            r.estimator.name(),
            r.segments,
            r.points,
            r.triangles,
            r.mesh_ms,
            r.render_ms,
            r.image.rmse,
            r.image.max,
            r.image.p99,
            r.image.silhouette_px,
            r.image.highlight_error,
            r.normal.max_deg,
            r.chord_error,
        )?;
    }
    Ok(())
}

/// The rows of one shape, scene, mode and estimator, in increasing segment count.
fn series<'a>(
    study: &'a Study,
    shape: &str,
    scene: StudyScene,
    mode: Shading,
    estimator: Estimator,
) -> Vec<&'a CaseResult> {
    let mut rows: Vec<&CaseResult> = study
        .rows
        .iter()
        .filter(|r| {
            r.shape == shape && r.scene == scene && r.mode == mode && r.estimator == estimator
        })
        .collect();
    rows.sort_by_key(|r| r.segments);
    rows
}

/// The first (coarsest) row whose RMSE is at most `bound` steps.
fn first_within(rows: &[&CaseResult], bound: f64) -> Option<CaseResult> {
    rows.iter()
        .find(|r| r.image.rmse <= bound)
        .map(|r| (*r).clone())
}

fn cost(r: &Option<CaseResult>) -> String {
    match r {
        Some(r) => format!("{} | {} | {:.2}", r.segments, r.triangles, r.total_ms()),
        None => "not reached | | ".to_string(),
    }
}

/// The study's shapes and scenes in sweep order.
fn combos(study: &Study) -> Vec<(String, StudyScene)> {
    let mut out = Vec::new();
    for s in &study.options.shapes {
        for &k in &study.options.scenes {
            out.push((s.trim_start_matches('@').to_string(), k));
        }
    }
    out
}

/// `summary.md`: how the study was run (the timing method), then per shape, scene and mode the smallest segment
/// count whose RMSE is at most 1 and 0.5 steps with what it costs, how many segments Gouraud and faceted need to
/// match Phong's error at the heat-map count, and the vertex-normal error of each estimator.
pub fn summary_markdown(study: &Study) -> String {
    let o = &study.options;
    let est = o.charted_estimator();
    let mut s = String::new();
    let _ = writeln!(s, "# revolve accuracy: what accuracy costs in time\n");
    let _ = writeln!(
        s,
        "Each case is a mesh rendered at {size}×{size} and compared with the exact ray-cast reference of the same \
         shape under the same camera and lights (`revolve::reference`). Image errors are in 8-bit sRGB steps over \
         the pixels both images cover, more than {m} px from any silhouette; `silhouette_px` counts the pixels \
         only one image covers.\n",
        size = o.size,
        m = crate::metrics::DEFAULT_SILHOUETTE_MARGIN
    );
    let _ = writeln!(
        s,
        "**Timing:** every time is the median of {} in-process runs on {} rayon thread(s): `mesh_ms` is mesh \
         generation (`revolve::revolve`), `render_ms` one `revolve::render` into a new image; \
         errors are measured outside the timed runs. Points: {}.\n",
        o.repeats,
        study.threads,
        match o.points {
            Some(p) => format!("{p} per profile"),
            None => "follow the segments (S/2 + 1 on a half circle or polyline, S around a torus's tube)".into(),
        }
    );
    let _ = writeln!(
        s,
        "## Segments needed for an RMSE of at most 1 and 0.5 steps ({} estimator)\n",
        est.name()
    );
    let _ = writeln!(
        s,
        "| shape | scene | mode | ≤ 1 step: segments | triangles | ms | ≤ 0.5 step: segments | triangles | ms |"
    );
    let _ = writeln!(s, "| --- | --- | --- | --- | --- | --- | --- | --- | --- |");
    for (shape, scene) in combos(study) {
        for &mode in &o.modes {
            let rows = series(study, &shape, scene, mode, est);
            let _ = writeln!(
                s,
                "| {shape} | {} | {} | {} | {} |",
                scene.name(),
                mode.name(),
                cost(&first_within(&rows, 1.0)),
                cost(&first_within(&rows, 0.5))
            );
        }
    }
    let heat = o.heatmap_count();
    if o.modes.contains(&Shading::Phong) {
        let _ = writeln!(
            s,
            "\n## Matching Phong at {heat} segments ({} estimator)\n",
            est.name()
        );
        let _ = writeln!(
            s,
            "The segments each mode needs to reach the RMSE that Phong has at {heat} segments, and the time it takes.\n"
        );
        let _ = writeln!(
            s,
            "| shape | scene | Phong at {heat}: RMSE | ms | mode | segments needed | triangles | ms | time ratio |"
        );
        let _ = writeln!(s, "| --- | --- | --- | --- | --- | --- | --- | --- | --- |");
        for (shape, scene) in combos(study) {
            let phong = series(study, &shape, scene, Shading::Phong, est);
            let Some(at) = phong.iter().find(|r| r.segments == heat) else {
                continue;
            };
            for &mode in o.modes.iter().filter(|&&m| m != Shading::Phong) {
                let rows = series(study, &shape, scene, mode, est);
                let need = first_within(&rows, at.image.rmse);
                let (segs, tris, ms, ratio) = match &need {
                    Some(r) => (
                        r.segments.to_string(),
                        r.triangles.to_string(),
                        format!("{:.2}", r.total_ms()),
                        format!("{:.1}×", r.total_ms() / at.total_ms()),
                    ),
                    None => (
                        format!("> {}", rows.last().map_or(0, |r| r.segments)),
                        String::new(),
                        String::new(),
                        String::new(),
                    ),
                };
                let _ = writeln!(
                    s,
                    "| {shape} | {} | {:.3} | {:.2} | {} | {segs} | {tris} | {ms} | {ratio} |",
                    scene.name(),
                    at.image.rmse,
                    at.total_ms(),
                    mode.name()
                );
            }
        }
    }
    let _ = writeln!(
        s,
        "\n## Vertex-normal error by estimator (largest angle from the exact normal, degrees)\n"
    );
    let mut header = String::from("| shape | estimator |");
    let mut rule = String::from("| --- | --- |");
    for seg in &o.segments {
        let _ = write!(header, " {seg} |");
        rule.push_str(" --- |");
    }
    let _ = writeln!(s, "{header}\n{rule}");
    for shape in &o.shapes {
        let shape = shape.trim_start_matches('@');
        for &e in &o.estimators {
            let mut line = format!("| {shape} | {} |", e.name());
            for &seg in &o.segments {
                let v = study
                    .rows
                    .iter()
                    .find(|r| r.shape == shape && r.estimator == e && r.segments == seg)
                    .map_or(String::new(), |r| format!("{:.2e}", r.normal.max_deg));
                let _ = write!(line, " {v} |");
            }
            let _ = writeln!(s, "{line}");
        }
    }
    let _ = writeln!(
        s,
        "\nThe chart `error_vs_time.svg` plots RMSE against total time (mesh + render) for the {} estimator; \
         `heatmap-SHAPE-SCENE-MODE.png` shows each pixel's error at {heat} segments.",
        est.name()
    );
    s
}

/// Steps at which a heat map saturates to white.
pub const HEATMAP_FULL_SCALE: u8 = 32;

/// A heat map as an image: black (no error) through red and yellow to white at [`HEATMAP_FULL_SCALE`] steps or
/// more; pixels only one image covers in cyan; pixels neither covers in dark grey; a label with the case and the
/// scale along the top.
pub fn heatmap_image(h: &Heatmap) -> Image {
    let mut img = Image::filled(h.size, h.size, [0.02; 3]);
    for (i, px) in img.pixels.iter_mut().enumerate() {
        *px = if h.silhouette[i] {
            [0.0, 0.75, 0.85]
        } else if h.covered[i] {
            let t = f32::from(h.steps[i].min(HEATMAP_FULL_SCALE)) / f32::from(HEATMAP_FULL_SCALE);
            // A "hot" ramp in display (sRGB) values, decoded to linear for the image.
            let c = [
                (3.0 * t).min(1.0),
                (3.0 * t - 1.0).clamp(0.0, 1.0),
                (3.0 * t - 2.0).clamp(0.0, 1.0),
            ];
            c.map(srgb_decode)
        } else {
            [0.02; 3]
        };
    }
    // Two short lines that fit the smallest study image (16 glyphs of 8 px in 160 px, less a margin).
    let label = format!("{} {}", h.mode.name(), h.segments);
    draw_text(&mut img, 4, 4, 1, &label, [0.9; 3]);
    let scale = format!("0-{HEATMAP_FULL_SCALE}+ steps");
    draw_text(&mut img, 4, 14, 1, &scale, [0.6; 3]);
    img
}

/// Writes every file of the study into `dir` (created if missing): `results.csv`, `summary.md`,
/// `error_vs_time.svg` and one `heatmap-SHAPE-SCENE-MODE.png` per heat map. `dir` must be empty or missing
/// unless `force`; each file is written to a temporary file and renamed, so an interrupted run leaves no
/// half-written file.
pub fn write_study(study: &Study, dir: &Path, force: bool) -> io::Result<Vec<String>> {
    if dir.exists() {
        if !dir.is_dir() {
            return Err(io::Error::other(format!(
                "{}: exists and is not a folder",
                dir.display()
            )));
        }
        let non_empty = fs::read_dir(dir)?.next().is_some();
        if non_empty && !force {
            return Err(io::Error::other(format!(
                "{}: the folder is not empty; choose another -o or pass --force to replace the study's files in it",
                dir.display()
            )));
        }
    } else {
        fs::create_dir_all(dir)?;
    }
    let mut written = Vec::new();
    let mut put = |name: String, f: &mut dyn FnMut(&mut dyn Write) -> io::Result<()>| {
        write_atomic(&dir.join(&name), |w| f(w))?;
        written.push(name);
        Ok::<(), io::Error>(())
    };
    put("results.csv".into(), &mut |w| write_csv(study, w))?;
    let summary = summary_markdown(study);
    put("summary.md".into(), &mut |w| {
        w.write_all(summary.as_bytes())
    })?;
    let svg = super::error_vs_time_svg(study).map_err(io::Error::other)?;
    put("error_vs_time.svg".into(), &mut |w| {
        w.write_all(svg.as_bytes())
    })?;
    for h in &study.heatmaps {
        let name = format!(
            "heatmap-{}-{}-{}.png",
            h.shape,
            h.scene.name(),
            h.mode.name()
        );
        let img = heatmap_image(h);
        put(name, &mut |w| img.write_png(w, false))?;
    }
    Ok(written)
}
