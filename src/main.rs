//! The `revolve` command line: a thin layer that parses flags into the library's option types, calls the
//! library, and turns errors into a message and a non-zero exit code.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::{Args, Parser, Subcommand};
use revolve::compare::{DEFAULT_PANEL_SIZE, check_image_size, image_size};
use revolve::raster;
use revolve::tolerance;
use revolve::{
    CompareOptions, Estimator, Mesh, PngCompression, Profile, RenderOptions, RevolveError,
    RevolveOptions, RevolveReport, Scene, Shading, Shape, revolve,
};

/// `println!` that never panics: a closed standard output (`revolve render --explain | head -3`) must not
/// abort the run, whose output file is still written.
macro_rules! say {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($t)*);
    }};
}

/// `eprintln!` that never panics (a closed standard error).
macro_rules! say_err {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), $($t)*);
    }};
}

/// Surfaces of revolution: profile curves to meshes with accurate normals, glTF/OBJ files, and
/// faceted / Gouraud / Phong renderings.
#[derive(Parser, Debug)]
#[command(name = "revolve", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Revolve a profile into a mesh and write it as .glb, .gltf (+ .bin) or .obj.
    Mesh(MeshCmd),
    /// Render a profile (or an OBJ or glTF mesh) to an 8-bit sRGB PNG with the software rasterizer.
    Render(RenderCmd),
    /// Render faceted, Gouraud and Phong side by side, one row per segment count, into one PNG.
    Compare(CompareCmd),
    /// Measure what accuracy costs in time: built-in shapes at many segment counts, every estimator and mode,
    /// against exact ray-cast references; writes results.csv, summary.md, error_vs_time.svg and heat maps.
    Accuracy(AccuracyCmd),
}

#[derive(Args, Debug)]
struct AccuracyCmd {
    /// Output folder (created if missing; must be empty unless --force).
    #[arg(long, short = 'o')]
    output: PathBuf,

    /// The reduced sweep: segments 4,8,16,32,64, estimators central,analytic, 160-pixel images, 3 runs per
    /// timing (under a minute on 2 cores). Lists given explicitly still override it.
    #[arg(long)]
    quick: bool,

    /// Shapes (comma-separated): sphere, ellipsoid, torus, cylinder, cone [default: sphere,torus,ellipsoid].
    #[arg(long, value_delimiter = ',')]
    shapes: Option<Vec<String>>,

    /// Scenes (comma-separated): specular (one key light, n_s = 200), rig (the default three lights), point (an
    /// attenuated point light and a local viewer) [default: specular,rig,point].
    #[arg(long, value_delimiter = ',')]
    scenes: Option<Vec<String>>,

    /// Shading modes (comma-separated) [default: faceted,gouraud,phong].
    #[arg(long, value_delimiter = ',')]
    modes: Option<Vec<Shading>>,

    /// Segment counts (comma-separated) [default: 4,8,16,32,64,128,256,512,1024].
    #[arg(long, short = 's', value_delimiter = ',')]
    segments: Option<Vec<u32>>,

    /// Tangent estimators (comma-separated); central (or else the first) is charted and heat-mapped
    /// [default: forward,central,weighted,analytic].
    #[arg(long, short = 'e', value_delimiter = ',')]
    estimators: Option<Vec<Estimator>>,

    /// Side of the square images in pixels [default: 384; 160 with --quick].
    #[arg(long)]
    size: Option<u32>,

    /// Timed runs per measurement; the median is reported [default: 5; 3 with --quick].
    #[arg(long)]
    repeats: Option<usize>,

    /// Profile points per shape [default: follow the segments: S/2+1 on a half circle, S around a torus's tube].
    #[arg(long)]
    points: Option<usize>,

    /// Segment count of the error heat maps (the nearest swept count is used).
    #[arg(long, default_value_t = revolve::accuracy::StudyOptions::DEFAULT_HEATMAP_SEGMENTS)]
    heatmap_segments: u32,

    /// Replace the study's files in a non-empty output folder.
    #[arg(long)]
    force: bool,

    /// Print nothing on success.
    #[arg(long, short = 'q')]
    quiet: bool,
}

fn run_accuracy(cmd: &AccuracyCmd) -> Result<()> {
    use revolve::accuracy::{StudyOptions, StudyScene, run, write_study};
    use std::io::IsTerminal;
    let mut opts = if cmd.quick {
        StudyOptions::quick()
    } else {
        StudyOptions::default()
    };
    if let Some(s) = &cmd.shapes {
        opts.shapes = s.clone();
    }
    if let Some(s) = &cmd.scenes {
        opts.scenes = s
            .iter()
            .map(|k| StudyScene::parse(k))
            .collect::<Result<_, _>>()?;
    }
    if let Some(m) = &cmd.modes {
        opts.modes = m.clone();
    }
    if let Some(s) = &cmd.segments {
        opts.segments = s.clone();
    }
    if let Some(e) = &cmd.estimators {
        opts.estimators = e.clone();
    }
    if let Some(n) = cmd.size {
        opts.size = n;
    }
    if let Some(n) = cmd.repeats {
        opts.repeats = n;
    }
    opts.points = cmd.points;
    opts.heatmap_segments = cmd.heatmap_segments;
    opts.validate()?;
    // Refuse a non-empty folder before the work, not after it.
    if cmd.output.is_dir() && !cmd.force && std::fs::read_dir(&cmd.output)?.next().is_some() {
        bail!(
            "{}: the folder is not empty; choose another -o or pass --force to replace the study's files in it",
            cmd.output.display()
        );
    }
    if cmd.output.exists() && !cmd.output.is_dir() {
        bail!("{}: exists and is not a folder", cmd.output.display());
    }
    let bar = if std::io::stderr().is_terminal() && !cmd.quiet {
        let bar = indicatif::ProgressBar::new(opts.case_count() as u64);
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:40} {pos}/{len} cases, {elapsed} (eta {eta})",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        bar
    } else {
        indicatif::ProgressBar::hidden()
    };
    let start = Instant::now();
    let study = run(&opts, &mut |done, _| bar.set_position(done as u64))?;
    bar.finish_and_clear();
    let files = write_study(&study, &cmd.output, cmd.force)
        .with_context(|| format!("{}: cannot write the study", cmd.output.display()))?;
    if !cmd.quiet {
        let maps = files.iter().filter(|f| f.starts_with("heatmap-")).count();
        say!(
            "accuracy -> {}: {} cases in {:.1} s; wrote results.csv, summary.md, error_vs_time.svg and {maps} heat maps",
            cmd.output.display(),
            study.rows.len(),
            start.elapsed().as_secs_f64(),
        );
    }
    Ok(())
}

/// Scene settings shared by `render` and `compare`.
#[derive(Args, Debug, Clone)]
struct SceneArgs {
    /// TOML scene file (camera, lights, material, background, image size, viewer); every key optional.
    /// Without one the object is framed from its bounding sphere under a default key, fill and rim light.
    #[arg(long)]
    scene: Option<PathBuf>,

    /// Camera azimuth, degrees around +y (0 looks from +z, 90 from +x), -360 to 360; overrides the scene.
    #[arg(long, allow_negative_numbers = true, value_name = "DEG")]
    azimuth: Option<f32>,

    /// Camera elevation, degrees above the horizon, -89.9 to 89.9 (negative looks from below).
    #[arg(long, allow_negative_numbers = true, value_name = "DEG")]
    elevation: Option<f32>,

    /// Eye distance from the target in bounding-sphere radii (> 0; without it the sphere just fits the view).
    #[arg(long, value_name = "RADII")]
    distance: Option<f32>,

    /// A preset viewpoint: front, side, top or iso (--azimuth or --elevation replace one of its angles).
    #[arg(long, value_name = "front|side|top|iso")]
    view: Option<revolve::View>,

    /// Samples per pixel (1, 4, 9 or 16) on a regular grid, averaged in linear light: anti-aliasing;
    /// overrides the scene's `[image] samples`.
    #[arg(long)]
    samples: Option<u32>,
}

impl SceneArgs {
    /// The scene file (or the default scene) with the command line's camera aim and samples applied: the flags
    /// win over the file, with the file's ranges.
    fn load(&self) -> Result<Scene> {
        let mut scene = match &self.scene {
            Some(p) => Scene::load(p)?,
            None => Scene::default(),
        };
        scene
            .aim(self.azimuth, self.elevation, self.distance, self.view)
            .map_err(|e| anyhow::anyhow!("--{e}"))?;
        if let Some(n) = self.samples {
            scene.set_samples(n).map_err(|e| anyhow::anyhow!("--{e}"))?;
        }
        Ok(scene)
    }
}

/// How the PNG is written (shared by `render` and `compare`).
#[derive(Args, Debug, Clone)]
struct PngArgs {
    /// PNG deflate level: fast (the default; a few ms), balanced or high (smaller files, tens of ms more).
    #[arg(long, default_value_t = PngCompression::DEFAULT)]
    png_compression: PngCompression,
}

#[derive(Args, Debug)]
struct RenderCmd {
    /// Segments around the axis (>= 3); not for a mesh input.
    #[arg(long, short = 's', default_value_t = RevolveOptions::DEFAULT_SEGMENTS)]
    segments: u32,

    #[command(flatten)]
    profile: ProfileArgs,

    #[command(flatten)]
    scene: SceneArgs,

    #[command(flatten)]
    png: PngArgs,

    /// Shading mode: faceted, gouraud or phong.
    #[arg(long, default_value_t = Shading::Phong)]
    shading: Shading,

    /// Image width in pixels (overrides the scene; default 800).
    #[arg(long)]
    width: Option<u32>,

    /// Image height in pixels (overrides the scene; default 800).
    #[arg(long)]
    height: Option<u32>,

    /// Output PNG file.
    #[arg(long, short = 'o')]
    output: PathBuf,

    /// Print the frame plan first: each effect simulated or skipped, with why, and the kernels that run.
    #[arg(long)]
    explain: bool,

    /// Overlay the visible triangle edges, one pixel wide, in black.
    #[arg(long)]
    wireframe: bool,

    /// Print nothing on success.
    #[arg(long, short = 'q')]
    quiet: bool,
}

#[derive(Args, Debug)]
struct CompareCmd {
    /// Segment counts, one row each (comma-separated, each >= 3).
    #[arg(long, short = 's', value_delimiter = ',', default_value = "8,16,64")]
    segments: Vec<u32>,

    #[command(flatten)]
    profile: ProfileArgs,

    #[command(flatten)]
    scene: SceneArgs,

    #[command(flatten)]
    png: PngArgs,

    /// Side of each square panel in pixels, 16 to 8192.
    #[arg(long, default_value_t = DEFAULT_PANEL_SIZE)]
    panel: u32,

    /// Leave out the labels (mode, segments, triangles, render time).
    #[arg(long)]
    no_labels: bool,

    /// Print each mode's frame plan (for the finest row) first: effects simulated or skipped, and kernels.
    #[arg(long)]
    explain: bool,

    /// A term sheet instead: one panel per term of Blinn-Phong (emission, ambient, diffuse, specular) and the
    /// total, each labelled with its formula, at the finest --segments count.
    #[arg(long, conflicts_with = "vary")]
    terms: bool,

    /// With --terms: split diffuse and specular into one panel per light.
    #[arg(long, requires = "terms")]
    per_light: bool,

    /// A parameter sweep instead: one column per value of KEY (shininess, specular, diffuse, ambient,
    /// emission, ambient-light, segments, estimator, crease, viewer, light.N.direction, light.N.position),
    /// e.g. shininess=5,20,80,320 or estimator=forward,central,weighted,analytic.
    #[arg(long, value_name = "KEY=V1,V2,...")]
    vary: Option<revolve::vary::Sweep>,

    /// The rows of a --terms or --vary sheet: faceted, gouraud, phong or all (default: phong for --terms, all
    /// for --vary).
    #[arg(long, value_name = "MODE|all")]
    shading: Option<String>,

    /// Leave the render times out of the labels (and render each panel once).
    #[arg(long)]
    no_times: bool,

    /// Overlay each panel's visible triangle edges, one pixel wide, in black.
    #[arg(long)]
    wireframe: bool,

    /// Also write NAME-scanline.svg beside the PNG: the intensity along row ROW of a panel (or `auto`: the
    /// row through the Phong panel's brightest pixel) in each mode, and its derivative, for the coarsest
    /// --segments count. Gouraud's derivative jumps at triangle edges (Mach bands), faceted steps, Phong's
    /// stays continuous.
    #[arg(long, value_name = "ROW|auto")]
    scanline: Option<String>,

    /// Also write an SVG of the profile with each point's normal as a short line (two at a crease; the exact
    /// normals beside them for a built-in shape): the normals the revolution rotates about the axis.
    #[arg(long, value_name = "FILE.svg")]
    normals: Option<PathBuf>,

    /// Output PNG file.
    #[arg(long, short = 'o')]
    output: PathBuf,

    /// Print nothing on success.
    #[arg(long, short = 'q')]
    quiet: bool,
}

/// Bytes of one pixel of a rendered image: linear RGB in `f32`.
const LINEAR_PIXEL_BYTES: u64 = 12;

/// Refuses a `width`×`height` image (plus `extra` bytes of other buffers) whose buffers would take more memory
/// than this machine can allocate ([`revolve::limits::check_memory`]), naming `hint` as the remedy: a failed
/// allocation aborts the process. Per pixel: the linear `f32` RGB pixels, the 8-bit RGB copy the PNG encoder
/// takes, and as much again for its deflated output at worst (it is kept in memory until written).
fn check_image_memory(width: u32, height: u32, extra: u64, hint: &str) -> Result<()> {
    let bytes = u64::from(width) * u64::from(height) * (LINEAR_PIXEL_BYTES + 3 + 3) + extra;
    if revolve::limits::check_memory(bytes).is_err() {
        bail!(
            "a {width}x{height} image would take {:.1} GiB, more memory than this machine can allocate: {hint}",
            bytes as f64 / (1u64 << 30) as f64
        );
    }
    Ok(())
}

/// How much larger than the object's bounding sphere `compare` frames: a margin so that no silhouette touches
/// the panel's edge or the label strip under it.
const COMPARE_LABEL_ROOM: f32 = 1.15;

fn check_png(path: &Path) -> Result<()> {
    if !path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("png"))
    {
        bail!("{}: the output must be a .png file", path.display());
    }
    Ok(())
}

fn run_render(cmd: &RenderCmd) -> Result<()> {
    check_png(&cmd.output)?;
    refuse_overwriting_input(Some(Path::new(&cmd.profile.profile)), &cmd.output)?;
    refuse_overwriting_input(cmd.scene.scene.as_deref(), &cmd.output)?;
    let mut scene = cmd.scene.load()?;
    // The scene file's limits, checked before the mesh is made.
    scene
        .set_size(cmd.width, cmd.height)
        .map_err(|e| anyhow::anyhow!("--{e}"))?;
    if cmd.profile.is_obj() {
        let flags = cmd.profile.revolution_flags(cmd.segments);
        if !flags.is_empty() {
            bail!(
                "{}: {} shape how a profile is revolved; a mesh file is drawn as it is (--crease does apply: it \
                 splits the normals the file lacks)",
                cmd.profile.profile,
                flags.join(", ")
            );
        }
    }
    let (mesh, chosen) = if cmd.profile.is_obj() {
        // Refuses --tolerance and --max-normal-error for an OBJ (`ProfileArgs::load` checks them, but an OBJ
        // never goes through it: they were silently ignored).
        cmd.profile.check_tolerances()?;
        (cmd.profile.read_mesh()?, String::new())
    } else {
        let (mesh, report) = cmd.profile.revolve(cmd.segments)?;
        (mesh, report.chosen_counts())
    };
    raster::check_scale(&mesh).with_context(|| format!("cannot render {}", cmd.profile.profile))?;
    let (camera, lighting, mut opts) = scene.resolve_mesh(&mesh);
    opts.shading = cmd.shading;
    opts.validate()?;
    // The image's buffers checked against the memory limits before they are allocated: a 16384² render under a
    // 2 GB address-space limit aborted ("memory allocation of 3221225472 bytes failed", exit 134) instead of
    // being refused.
    let samples = scene.image.samples;
    // Supersampling renders `samples` times the pixels (the enlarged frame is the one held in memory).
    check_image_memory(
        opts.width,
        opts.height,
        u64::from(opts.width) * u64::from(opts.height) * u64::from(samples) * LINEAR_PIXEL_BYTES,
        "use a smaller --width and --height (or the scene's [image] size), or fewer --samples",
    )?;
    if cmd.explain {
        say!("{}", raster::plan_frame(&mesh, &camera, &lighting, &opts));
    }
    let start = Instant::now();
    let (mut image, stats) =
        revolve::supersample::render_supersampled(&mesh, &camera, &lighting, &opts, samples)
            .map_err(|e| anyhow::anyhow!("--samples {samples}: {e}"))?;
    if cmd.wireframe {
        revolve::wireframe::overlay_wireframe(
            &mut image,
            &mesh,
            &camera,
            revolve::compare::WIREFRAME_COLOR,
        );
    }
    let ms = start.elapsed().as_secs_f64() * 1e3;
    image
        .save_png_with(&cmd.output, scene.image.linear, cmd.png.png_compression)
        .with_context(|| format!("{}: cannot write", cmd.output.display()))?;
    if stats.shaded_pixels == 0 && mesh.triangle_count() > 0 {
        say_err!(
            "note: {}: the image shows none of the mesh (the camera sees none of it, or it covers no pixel \
             centre); check the scene's camera",
            cmd.profile.profile
        );
    }
    if !cmd.quiet {
        say!(
            "{} -> {}: {}x{} {}, {} triangles ({} drawn){chosen}, {} shaded pixels, {ms:.1} ms",
            cmd.profile.profile,
            cmd.output.display(),
            opts.width,
            opts.height,
            opts.shading.name(),
            stats.triangles,
            stats.triangles_drawn,
            stats.shaded_pixels
        );
    }
    Ok(())
}

impl CompareCmd {
    /// The finest of the --segments counts: what a sheet or the normals plot revolves at.
    fn finest(&self) -> u32 {
        self.segments
            .iter()
            .copied()
            .max()
            .unwrap_or(RevolveOptions::DEFAULT_SEGMENTS)
    }
}

fn run_compare(cmd: &CompareCmd) -> Result<()> {
    check_png(&cmd.output)?;
    refuse_overwriting_input(cmd.profile.input_path(), &cmd.output)?;
    refuse_overwriting_input(cmd.scene.scene.as_deref(), &cmd.output)?;
    if cmd.profile.is_obj() {
        bail!(
            "{}: compare revolves a profile at several segment counts; it takes no mesh file",
            cmd.profile.profile
        );
    }
    if cmd.segments.is_empty() {
        bail!("--segments needs at least one count");
    }
    let rows_asked = if cmd.profile.tolerance.is_some() || cmd.profile.max_normal_error.is_some() {
        1
    } else {
        cmd.segments.len()
    };
    let opts = CompareOptions {
        panel: cmd.panel,
        label: !cmd.no_labels,
        times: !cmd.no_times,
        wireframe: cmd.wireframe,
        ..CompareOptions::default()
    };
    opts.validate().map_err(|e| anyhow::anyhow!("--{e}"))?;
    let scene = cmd.scene.load()?;
    let opts = CompareOptions {
        samples: scene.image.samples,
        ..opts
    };
    if cmd.shading.is_some() && !cmd.terms && cmd.vary.is_none() {
        bail!(
            "--shading picks the rows of a --terms or --vary sheet; the comparison always shows all three modes"
        );
    }
    if cmd.terms || cmd.vary.is_some() {
        return run_sheet(cmd, &opts, &scene);
    }
    let (width, height) = image_size(rows_asked, &opts);
    check_image_size(width, height).map_err(|e| {
        anyhow::anyhow!(
            "--panel {} with {rows_asked} segment counts: {e}; use fewer segment counts or a smaller --panel",
            cmd.panel
        )
    })?;
    // One panel is rendered at a time beside the whole image (see `check_image_memory`).
    check_image_memory(
        width,
        height,
        u64::from(cmd.panel).pow(2) * u64::from(opts.samples) * LINEAR_PIXEL_BYTES,
        "use fewer segment counts or a smaller --panel",
    )?;
    let (prof, _) = cmd.profile.load()?;
    write_normals(cmd, &prof)?;
    // With a tolerance there is one row, at the segment count it chooses.
    let counts = if cmd.profile.tolerance.is_some() || cmd.profile.max_normal_error.is_some() {
        &[RevolveOptions::DEFAULT_SEGMENTS][..]
    } else {
        &cmd.segments[..]
    };
    // One camera and one set of lights for every panel, framed on the finest mesh; panels are square. The
    // meshes are made one row at a time, so only one is held at once (and the finest, for framing, first).
    let finest = counts
        .iter()
        .copied()
        .max()
        .unwrap_or(RevolveOptions::DEFAULT_SEGMENTS);
    let (first, report) = revolve_named(&prof, &cmd.profile.options(finest), &cmd.profile.profile)?;
    let (center, radius) = first.enclosing_sphere().unwrap_or((glam::Vec3::ZERO, 1.0));
    // Frame a slightly larger sphere so the labels along each panel's top edge do not cover the object.
    let camera = scene.camera_for_sphere(center, radius * COMPARE_LABEL_ROOM, 1.0);
    let lighting = scene.lighting(&camera);
    write_scanline(
        cmd,
        &prof,
        &opts,
        &camera,
        &lighting,
        scene.image.background,
        scene.image.linear,
    )?;
    let lanes = RenderOptions::default().lanes;
    lanes.resolve()?;
    if cmd.explain {
        for shading in Shading::ALL {
            let ropts = RenderOptions {
                width: cmd.panel,
                height: cmd.panel,
                background: scene.image.background,
                shading,
                lanes,
                general: false,
            };
            say!("{}", raster::plan_frame(&first, &camera, &lighting, &ropts));
        }
    }
    let mut image = revolve::compare::canvas(counts.len(), &opts);
    let mut drawn = Vec::with_capacity(counts.len());
    let mut finest_mesh = Some((report.segments, first));
    for (row, &s) in counts.iter().enumerate() {
        let (segments, mesh) = match finest_mesh.take_if(|_| s == finest) {
            Some(m) => m,
            None => {
                let (mesh, report) =
                    revolve_named(&prof, &cmd.profile.options(s), &cmd.profile.profile)?;
                (report.segments, mesh)
            }
        };
        revolve::compare::draw_row(
            &mut image,
            row,
            segments,
            &mesh,
            &camera,
            &lighting,
            scene.image.background,
            &opts,
        );
        drawn.push(segments);
    }
    image
        .save_png_with(&cmd.output, scene.image.linear, cmd.png.png_compression)
        .with_context(|| format!("{}: cannot write", cmd.output.display()))?;
    if !cmd.quiet {
        say!(
            "{} -> {}: {}x{}, {} rows (segments {:?}) x faceted, gouraud, phong",
            cmd.profile.profile,
            cmd.output.display(),
            image.width,
            image.height,
            drawn.len(),
            drawn
        );
    }
    Ok(())
}

/// `compare --scanline ROW|auto`: the intensity along one panel row in each mode, and its derivative, as
/// `NAME-scanline.svg` beside the PNG, for the coarsest --segments count.
#[allow(clippy::too_many_arguments)]
fn write_scanline(
    cmd: &CompareCmd,
    prof: &Profile,
    opts: &CompareOptions,
    camera: &revolve::Camera,
    lighting: &revolve::Lighting,
    background: glam::Vec3,
    linear: bool,
) -> Result<()> {
    let Some(spec) = &cmd.scanline else {
        return Ok(());
    };
    let coarsest = cmd
        .segments
        .iter()
        .copied()
        .min()
        .unwrap_or(RevolveOptions::DEFAULT_SEGMENTS);
    let (mesh, _) = revolve_named(prof, &cmd.profile.options(coarsest), &cmd.profile.profile)?;
    let layout = opts.layout(1, 1, 0);
    let images: Vec<(Shading, revolve::Image)> = Shading::ALL
        .iter()
        .map(|&m| {
            let ropts = CompareOptions::panel_options(&layout, background, m);
            let untimed = CompareOptions {
                times: false,
                ..opts.clone()
            };
            (m, untimed.render_panel(&mesh, camera, lighting, &ropts).0.0)
        })
        .collect();
    let row = match spec.trim() {
        "auto" => revolve::scanline::highlight_row(&images[2].1),
        r => match r.parse::<u32>() {
            Ok(n) if n < layout.panel => n,
            _ => bail!(
                "--scanline {}: expected a row from 0 to {} (the panel's height less one) or auto",
                revolve::echo::text(r),
                layout.panel - 1
            ),
        },
    };
    let curves: Vec<(&str, Vec<f64>)> = images
        .iter()
        .map(|(m, img)| {
            (
                m.name(),
                revolve::scanline::scanline_unrounded(img, row, linear),
            )
        })
        .collect();
    let title = format!(
        "{}, {coarsest} segments, 8-bit levels before rounding",
        cmd.profile.profile
    );
    let svg = revolve::scanline::plot_svg(&curves, row, &title)
        .map_err(|e| anyhow::anyhow!("--scanline: {e}"))?;
    let stem = cmd
        .output
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let path = cmd.output.with_file_name(format!("{stem}-scanline.svg"));
    refuse_overwriting_input(cmd.profile.input_path(), &path)?;
    revolve::output::write_atomic(&path, |w| w.write_all(svg.as_bytes()))
        .with_context(|| format!("{}: cannot write", path.display()))?;
    if !cmd.quiet {
        say!(
            "{} -> {}: row {row} in each mode",
            cmd.profile.profile,
            path.display()
        );
    }
    Ok(())
}

/// `compare --normals FILE.svg`: the profile and its normals, written atomically.
fn write_normals(cmd: &CompareCmd, prof: &Profile) -> Result<()> {
    let Some(path) = &cmd.normals else {
        return Ok(());
    };
    if !path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("svg"))
    {
        bail!("{}: --normals writes an .svg file", path.display());
    }
    refuse_overwriting_input(cmd.profile.input_path(), path)?;
    refuse_overwriting_input(cmd.scene.scene.as_deref(), path)?;
    let segments = cmd.finest();
    let opts = cmd.profile.options(segments);
    let title = format!(
        "{}: profile normals ({} estimator)",
        cmd.profile.profile,
        opts.estimator.name()
    );
    let svg = revolve::normals_plot::profile_normals_svg(prof, &opts, &title)
        .map_err(|e| anyhow::anyhow!("{}: {e}", cmd.profile.profile))?;
    revolve::output::write_atomic(path, |w| w.write_all(svg.as_bytes()))
        .with_context(|| format!("{}: cannot write", path.display()))?;
    Ok(())
}

/// `compare --terms` and `compare --vary`: a sheet of terms or of one parameter's values, one row per mode.
fn run_sheet(cmd: &CompareCmd, opts: &CompareOptions, scene: &Scene) -> Result<()> {
    let modes: Vec<Shading> = match cmd.shading.as_deref().map(str::trim) {
        Some("all") => Shading::ALL.to_vec(),
        Some(m) => vec![
            m.parse::<Shading>()
                .map_err(|e| anyhow::anyhow!("--shading: {e} (or all)"))?,
        ],
        None if cmd.terms => vec![Shading::Phong],
        None => Shading::ALL.to_vec(),
    };
    let (prof, _) = cmd.profile.load()?;
    write_normals(cmd, &prof)?;
    let segments = cmd.finest();
    let revolve_opts = cmd.profile.options(segments);
    let (mesh, _) = revolve_named(&prof, &revolve_opts, &cmd.profile.profile)?;
    let (center, radius) = mesh.enclosing_sphere().unwrap_or((glam::Vec3::ZERO, 1.0));
    let camera = scene.camera_for_sphere(center, radius, 1.0);
    let lighting = scene.lighting(&camera);
    let background = scene.image.background;
    write_scanline(
        cmd,
        &prof,
        opts,
        &camera,
        &lighting,
        background,
        scene.image.linear,
    )?;
    let cols = match &cmd.vary {
        Some(s) => s.values.len(),
        None => revolve::terms::terms(&lighting, cmd.per_light).len(),
    };
    let (width, height) = opts.layout(cols, modes.len(), 3).size();
    check_image_size(width, height)
        .map_err(|e| anyhow::anyhow!("{e}; use fewer values or a smaller --panel"))?;
    check_image_memory(
        width,
        height,
        u64::from(cmd.panel).pow(2) * u64::from(opts.samples) * LINEAR_PIXEL_BYTES,
        "use fewer values or a smaller --panel",
    )?;
    let image = match &cmd.vary {
        Some(sweep) => revolve::vary::sweep_sheet(
            &prof,
            &revolve_opts,
            sweep,
            &modes,
            &camera,
            &lighting,
            background,
            opts,
        )
        .map_err(|e| anyhow::anyhow!("--vary {sweep}: {e}"))?,
        None => revolve::terms::term_sheet(
            &mesh,
            &camera,
            &lighting,
            &modes,
            cmd.per_light,
            background,
            opts,
        ),
    };
    image
        .save_png_with(&cmd.output, scene.image.linear, cmd.png.png_compression)
        .with_context(|| format!("{}: cannot write", cmd.output.display()))?;
    if !cmd.quiet {
        let what = match &cmd.vary {
            Some(s) => format!("{} values of {}", s.values.len(), s.name),
            None => format!("{cols} terms"),
        };
        let names: Vec<&str> = modes.iter().map(|m| m.name()).collect();
        say!(
            "{} -> {}: {}x{}, {what} x {}",
            cmd.profile.profile,
            cmd.output.display(),
            image.width,
            image.height,
            names.join(", ")
        );
    }
    Ok(())
}

/// Where the profile comes from and how it is revolved (shared by every subcommand).
#[derive(Args, Debug, Clone)]
struct ProfileArgs {
    /// Profile file (one `x y` point per line, `#` comments, `closed`), or a built-in analytic shape:
    /// @sphere, @ellipsoid, @torus, @cylinder, @cone, with optional parameters such as @torus:R=1,r=0.25.
    profile: String,

    /// Sweep angle in degrees (0 < sweep <= 360); a partial sweep of a solid gets flat cut faces.
    #[arg(long, default_value_t = RevolveOptions::DEFAULT_SWEEP_DEG, allow_negative_numbers = true)]
    sweep: f64,

    /// Start angle in degrees.
    #[arg(long, default_value_t = RevolveOptions::DEFAULT_START_DEG, allow_negative_numbers = true)]
    start: f64,

    /// Tangent estimator: forward, central (the lecture's), weighted, or analytic (built-in shapes only).
    #[arg(long, short = 'e', default_value_t = Estimator::Central)]
    estimator: Estimator,

    /// Crease angle in degrees: sharper turns split the vertex (180 = never).
    #[arg(long, default_value_t = RevolveOptions::DEFAULT_CREASE_DEG, allow_negative_numbers = true)]
    crease: f64,

    /// Leave out texture coordinates (the seam is then shared and the surface watertight).
    #[arg(long)]
    no_uvs: bool,

    /// Close an open profile's off-axis ends with flat disks.
    #[arg(long)]
    caps: bool,

    /// Reverse an open profile (turn the surface inside out); solids are oriented automatically.
    #[arg(long)]
    flip: bool,

    /// Merge points closer than this fraction of the profile's size.
    #[arg(long, default_value_t = RevolveOptions::DEFAULT_MERGE_TOLERANCE, allow_negative_numbers = true)]
    merge_tolerance: f64,

    /// Number of points sampled on a built-in @shape; when not given, --tolerance and --max-normal-error
    /// choose it for a round shape [default: 64].
    #[arg(long)]
    points: Option<usize>,

    /// Ask for accuracy instead of segments: the smallest segment count whose chord error (the mesh's largest
    /// distance from the surface of revolution of the profile polyline) is at most T, in the profile's units.
    /// For a round @shape without --points, half of T goes to choosing the points (the polyline's distance
    /// from the exact curve) and half to the segments, so the mesh lies within T of the exact surface.
    #[arg(
        long,
        value_name = "T",
        conflicts_with = "segments",
        allow_negative_numbers = true
    )]
    tolerance: Option<f64>,

    /// Ask for accuracy instead of segments: the smallest segment count whose faceted normal error (the
    /// largest angle between a face normal and the surface's normal at its corners) is at most DEG degrees.
    /// For a round @shape without --points, half goes to choosing the points, as with --tolerance.
    #[arg(
        long,
        value_name = "DEG",
        conflicts_with = "segments",
        allow_negative_numbers = true
    )]
    max_normal_error: Option<f64>,
}

/// Points sampled on a built-in @shape when neither --points nor a tolerance says otherwise.
const DEFAULT_SHAPE_POINTS: usize = 64;

impl ProfileArgs {
    /// Whether the tolerances are split between the profile's points and the segments: a round @shape whose
    /// point count the user left to the tolerance.
    fn splits_budget(&self) -> bool {
        self.points.is_none()
            && self
                .profile
                .strip_prefix('@')
                .and_then(|spec| Shape::parse(spec).ok())
                .is_some_and(|shape| !shape.is_polyline())
    }

    fn options(&self, segments: u32) -> RevolveOptions {
        let share = if self.splits_budget() { 0.5 } else { 1.0 };
        RevolveOptions {
            tolerance: self.tolerance.map(|t| t * share),
            max_normal_error_deg: self.max_normal_error.map(|d| d * share),
            max_buffer_bytes: None,
            segments,
            sweep_deg: self.sweep,
            start_deg: self.start,
            estimator: self.estimator,
            crease_deg: self.crease,
            uvs: !self.no_uvs,
            caps: self.caps,
            flip: self.flip,
            merge_tolerance: self.merge_tolerance,
        }
    }

    /// The input file, if the profile is one (not a built-in shape).
    fn input_path(&self) -> Option<&Path> {
        (!self.profile.starts_with('@')).then(|| Path::new(&self.profile))
    }

    /// Whether the input is a mesh file (`.obj`, `.glb`, `.gltf`) rather than a profile (only `render` takes
    /// one).
    fn is_obj(&self) -> bool {
        Path::new(&self.profile).extension().is_some_and(|e| {
            ["obj", "glb", "gltf"]
                .iter()
                .any(|m| e.eq_ignore_ascii_case(m))
        })
    }

    /// Reads the mesh file: OBJ through tobj, glTF through the gltf crate, normals it lacks split at `--crease`.
    fn read_mesh(&self) -> Result<Mesh> {
        let path = Path::new(&self.profile);
        let gltf = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("glb") || e.eq_ignore_ascii_case("gltf"));
        Ok(if gltf {
            revolve::import::read_gltf(path, self.crease)?
        } else {
            revolve::import::read_obj_with_crease(path, self.crease)?
        })
    }

    /// The profile, and for a @shape whose points a tolerance chose, how many.
    fn load(&self) -> Result<(Profile, Option<usize>)> {
        self.check_tolerances()?;
        let Some(spec) = self.profile.strip_prefix('@') else {
            return Ok((Profile::load(Path::new(&self.profile))?, None));
        };
        let shape = Shape::parse(spec)?;
        let (points, chosen) = match self.points {
            Some(n) => (
                Shape::check_points(n).map_err(|e| anyhow::anyhow!("--{e}"))?,
                None,
            ),
            None => match self.shape_points(&shape)? {
                Some(n) => (n, Some(n)),
                None => (DEFAULT_SHAPE_POINTS, None),
            },
        };
        Ok((
            shape.profile(points).with_source(self.profile.clone()),
            chosen,
        ))
    }

    /// The point count a tolerance asks of a round shape (half the budget, see [`ProfileArgs::splits_budget`]);
    /// `None` without a tolerance, or for a polyline shape.
    fn shape_points(&self, shape: &Shape) -> Result<Option<usize>> {
        let err = |e: tolerance::ToleranceError| {
            anyhow::Error::new(e).context(format!("cannot sample {}", self.profile))
        };
        let mut n: Option<usize> = None;
        if let Some(t) = self.tolerance {
            let by_t = tolerance::shape_points_for_tolerance(shape, 0.5 * t).map_err(err)?;
            n = n.max(by_t);
        }
        if let Some(deg) = self.max_normal_error {
            let by_deg = tolerance::shape_points_for_normal_error(shape, 0.5 * deg).map_err(err)?;
            n = n.max(by_deg);
        }
        Ok(n)
    }

    /// Checks the tolerances as the user gave them (before any share of them is passed on).
    fn check_tolerances(&self) -> Result<()> {
        if let Some(t) = self.tolerance {
            tolerance::check_tolerance("--tolerance", t)?;
        }
        if let Some(deg) = self.max_normal_error {
            tolerance::check_angle("--max-normal-error", deg)?;
        }
        if self.is_obj() && (self.tolerance.is_some() || self.max_normal_error.is_some()) {
            bail!(
                "{}: --tolerance and --max-normal-error choose how finely a profile is revolved; a mesh file is drawn as it is",
                self.profile
            );
        }
        Ok(())
    }

    /// [`revolve_named`]'s errors, except that a mesh too large for the limits, asked for by a tolerance, names
    /// the flag to change (not the segments the user did not give).
    fn revolve_error(&self, e: RevolveError, points: Option<usize>) -> anyhow::Error {
        let flag = match (self.tolerance, self.max_normal_error) {
            (Some(t), _) => format!("--tolerance {}", revolve::echo::number(t)),
            (None, Some(d)) => format!("--max-normal-error {}", revolve::echo::number(d)),
            (None, None) => return named_error(e, &self.profile),
        };
        let asks = points
            .map(|p| format!("{p} profile points and "))
            .unwrap_or_default();
        let (what, why) = match e {
            RevolveError::TooManyVertices { vertices } => (
                format!("{vertices} vertices"),
                "more than 32-bit indices can address".to_string(),
            ),
            RevolveError::OutOfMemory {
                vertices, bytes, ..
            } => (
                format!("{vertices} vertices"),
                format!(
                    "{:.1} GiB, more memory than this machine can allocate",
                    bytes as f64 / (1u64 << 30) as f64
                ),
            ),
            e => return named_error(e, &self.profile),
        };
        anyhow::anyhow!(
            "cannot revolve {}: {flag} asks for {asks}a mesh of {what}, {why}: choose a larger tolerance",
            self.profile
        )
    }

    /// The revolution flags given with other than their defaults (`--segments` from the command), which mean
    /// nothing for a mesh file: it is drawn as it is.
    fn revolution_flags(&self, segments: u32) -> Vec<&'static str> {
        let d = RevolveOptions::default();
        [
            ("--segments", segments != d.segments),
            ("--sweep", self.sweep != d.sweep_deg),
            ("--start", self.start != d.start_deg),
            ("--estimator", self.estimator != d.estimator),
            ("--no-uvs", self.no_uvs),
            ("--caps", self.caps),
            ("--flip", self.flip),
            (
                "--merge-tolerance",
                self.merge_tolerance != d.merge_tolerance,
            ),
            ("--points", self.points.is_some()),
        ]
        .into_iter()
        .filter_map(|(flag, given)| given.then_some(flag))
        .collect()
    }

    /// Revolves the profile with `segments` (or the count the tolerances choose).
    fn revolve(&self, segments: u32) -> Result<(Mesh, RevolveReport)> {
        self.revolve_for(segments, None)
    }

    /// [`ProfileArgs::revolve`], refusing before generating a mesh whose buffers exceed `max_buffer_bytes`.
    fn revolve_for(
        &self,
        segments: u32,
        max_buffer_bytes: Option<u64>,
    ) -> Result<(Mesh, RevolveReport)> {
        let (prof, points) = self.load()?;
        let opts = RevolveOptions {
            max_buffer_bytes,
            ..self.options(segments)
        };
        let (mesh, mut report) =
            revolve(&prof, &opts).map_err(|e| self.revolve_error(e, points))?;
        report.points_chosen = points;
        Ok((mesh, report))
    }
}

#[derive(Args, Debug)]
struct MeshCmd {
    /// Segments around the axis (>= 3).
    #[arg(long, short = 's', default_value_t = RevolveOptions::DEFAULT_SEGMENTS)]
    segments: u32,

    #[command(flatten)]
    profile: ProfileArgs,

    /// Output file: .glb, .gltf (writes a .bin beside it) or .obj.
    #[arg(long, short = 'o')]
    output: PathBuf,

    /// Print nothing on success.
    #[arg(long, short = 'q')]
    quiet: bool,
}

/// The buffer budget of a `.glb` output: the container's 32-bit length less room for its headers and JSON
/// chunk (a few KiB), so a mesh too large for it is refused before it is generated, not after.
fn glb_budget(output: &Path) -> Option<u64> {
    (revolve::export::Format::from_path(output).ok() == Some(revolve::export::Format::Glb))
        .then_some(u64::from(u32::MAX) - (1 << 20))
}

/// Revolves, naming the input in errors that do not already name it (option errors).
fn revolve_named(
    prof: &Profile,
    opts: &RevolveOptions,
    name: &str,
) -> Result<(Mesh, RevolveReport)> {
    revolve(prof, opts).map_err(|e| named_error(e, name))
}

/// A revolution error, naming the input where the error itself does not (option errors).
fn named_error(e: RevolveError, name: &str) -> anyhow::Error {
    match e {
        RevolveError::BadOption { .. }
        | RevolveError::TooManyVertices { .. }
        | RevolveError::OutOfMemory { .. }
        | RevolveError::BeyondFormat { .. }
        | RevolveError::Tolerance(_) => {
            anyhow::Error::new(e).context(format!("cannot revolve {name}"))
        }
        e => e.into(),
    }
}

fn refuse_overwriting_input(input: Option<&Path>, output: &Path) -> Result<()> {
    if let Some(input) = input
        && revolve::output::same_file(input, output)
    {
        bail!(
            "{}: output would replace the input {}; choose another -o",
            output.display(),
            input.display()
        );
    }
    Ok(())
}

fn run_mesh(cmd: &MeshCmd) -> Result<()> {
    // Check the output format before any work.
    revolve::export::Format::from_path(&cmd.output)?;
    refuse_overwriting_input(cmd.profile.input_path(), &cmd.output)?;
    if revolve::export::Format::from_path(&cmd.output)? == revolve::export::Format::Gltf {
        // A .gltf brings its .bin along: that must not replace the input either.
        refuse_overwriting_input(
            cmd.profile.input_path(),
            &revolve::export::gltf_bin_path(&cmd.output),
        )?;
    }
    let (mesh, report) = cmd
        .profile
        .revolve_for(cmd.segments, glb_budget(&cmd.output))?;
    revolve::export::save(&mesh, &cmd.output)?;
    if !cmd.quiet {
        say!(
            "{} -> {}: {report}",
            cmd.profile.profile,
            cmd.output.display()
        );
    }
    Ok(())
}

fn main() -> ExitCode {
    // Ctrl-C, SIGTERM and SIGHUP abandon the run: its temporary files go with it (130 = 128 + SIGINT, the
    // shell's convention for a run ended by a signal).
    let _ = ctrlc::set_handler(|| {
        revolve::output::remove_temporaries();
        std::process::exit(130);
    });
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Mesh(cmd) => run_mesh(cmd),
        Command::Render(cmd) => run_render(cmd),
        Command::Compare(cmd) => run_compare(cmd),
        Command::Accuracy(cmd) => run_accuracy(cmd),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            say_err!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
