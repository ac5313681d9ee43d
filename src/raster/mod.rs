//! The software rasterizer (SPEC §7): a [`Mesh`] seen by a [`Camera`] becomes a linear-RGB [`Image`].
//!
//! # Stages
//!
//! Data flows one way through small stages, each in its own file:
//!
//! ```text
//! vertex ──▶ bin ──▶ per band: setup (+ clip) ─▶ coverage ─▶ depth ──▶ resolve (shade) ──▶ write
//! ```
//!
//! 1. **vertex** (`vertex.rs`; the vertex types and the viewport in `projected.rs`): every position goes to
//!    homogeneous *pixel* coordinates `(X·w, Y·w, z, w)` with one matrix (glam's `view_projection` followed by the
//!    viewport), gets an outcode against the clip planes and, when it is inside all of them, its snapped
//!    fixed-point position (shared by the ~6 triangles around it), stored as a structure of arrays so that binning
//!    reads only the 16-byte heads (snapped position, `1/w`, outcode). One kernel over the lane layer, at the
//!    plan's width (one, four, eight or sixteen vertices at a time), bit for bit the scalar stage.
//! 2. **bin** (`bin.rs`): per triangle, in parallel chunks, the cheap tests on the vertex stage's exact values —
//!    a non-finite vertex or an out-of-range index, wholly outside one clip plane, zero snapped area, a culled
//!    back face, a pixel box with no pixel centre — and the triangle's index, with its three vertex indices, is
//!    listed, in input order, under each horizontal band of [`BAND_ROWS`] rows its pixel box touches. A
//!    triangle touching a clip plane (rare) is listed under every band. With AVX2 the tests run on eight
//!    triangles at once (`lanes/bin8.rs`, with the tests `lanes/classify8.rs` shares with setup), the same
//!    decisions.
//! 3. **setup** (`setup.rs`; clipping in `clip.rs`, the plane equations in `interp.rs`): *sort-first*: each band
//!    sets up its own triangles, in input order, and hands each piece straight to the depth pass, so pieces never
//!    travel through memory and a triangle spanning several bands is set up identically in each. With AVX2 a band's
//!    *small* triangles (unclipped, box at most sixteen pixels wide, extents where the edge functions are exact in
//!    `i32`: nearly every triangle of a finely revolved mesh) are set up eight at a time in SIMD lanes
//!    (`lanes/setup8.rs`, into a `batch.rs` batch) with the same integer and float operations, so every value is
//!    the scalar setup's bit for bit. Before an unclipped triangle's perspective planes and shade record are made,
//!    the depth pass is asked whether its piece is *hidden*: every pixel of its box in the band already holds a
//!    depth at or below a proven lower bound of the piece's own depth (the least vertex depth less the `f32`
//!    evaluation's error bound). A hidden piece could not win a single depth test, so dropping it changes no pixel;
//!    on the vase it drops most of the inside wall, drawn after the outside wall in front of it. A batch of eight
//!    is tested before any of it is drawn (depths only decrease, so a piece hidden then is hidden at its turn):
//!    first the union of its boxes under the least of its floors, then lane by lane up to the first that is not
//!    hidden. A triangle touching a plane is clipped in homogeneous space *before* the divide — near `z >= 0`
//!    (glam's directx depth range), far `z <= w`, a tiny `w >= W_MIN`, and a guard band [`GUARD_BAND`] pixels wide
//!    around the image — with Sutherland–Hodgman, so nothing behind the eye is ever drawn and every coordinate that
//!    reaches fixed point is bounded. The far plane is clipped geometrically (not only depth-tested) so that depths
//!    stay in `[0, 1]`. Vertices are snapped to a grid of [`SUBPIXEL_BITS`] fractional bits, a clipped polygon is
//!    fanned into pieces, and each piece gets three integer edge functions with the top-left rule folded into a
//!    bias. An unclipped triangle's facing is the sign of its exact snapped area (the triangle coverage draws); a
//!    clipped one's is the sign of its homogeneous 3×3 determinant (valid even across the eye plane), and a piece
//!    of it whose snapped area is zero or disagrees (a sliver folded over by snapping) is dropped. Back faces of
//!    closed meshes are culled.
//! 4. **coverage** (`coverage.rs`): per band, per piece, per row, the span of pixel centres inside all three
//!    edges, stepped exactly from row to row (an integer DDA on `i64` edge functions; boxes at most a few
//!    pixels wide test their pixels directly instead). Two triangles that share an edge cover each pixel
//!    centre on it exactly once.
//! 5. **depth** (`depth.rs`; the band's buffers in `band.rs`): an `f32` z-buffer per band, cleared to the far value
//!    1.0, test *less*; the winner's record id is kept (faceted, and Phong whose shader needs the surface point),
//!    or the winner's blended vertex attributes (`AttrPlanes` evaluated at the pixel: the normal for Phong without
//!    a surface point, the colours and their perspective divisor for Gouraud), and the band's columns (those of the
//!    boxes of the pieces drawn, which hold every covered pixel) are noted. This is a deferred design: nothing is
//!    shaded yet, so hidden surfaces cost no lighting. On x86-64 CPUs with AVX2 (detected at run time) a piece at
//!    most sixteen pixels wide is tested a row of eight or sixteen pixels at a time (the *stamp*: exact `i32` edge
//!    functions and the same float depths, so the result is bit for bit the span-by-span pass's), and so is the
//!    hidden test (`stamp.rs`).
//! 6. **resolve** (`resolve.rs`; the per-frame shade stage and its modes in `fragment.rs`, unit normals by the
//!    lane layer's one normalisation): every covered pixel is shaded exactly once; outside the band's columns the
//!    background is filled without reading the z-buffer. From blended attributes, a row is resolved a group of
//!    one, four, eight or sixteen pixels at a time (one kernel, at the plan's width): Phong renormalises and
//!    lights the normals, Gouraud divides the colours. Otherwise run by run (a run is a stretch of one row showing
//!    one triangle, whose vertex data is fetched once): faceted looks each pixel's triangle colour up in a table
//!    (lit a group of triangles at a time); Phong with a surface point collects a row's points and normals and
//!    lights the row a group at a time. Perspective-correct barycentrics come from plane equations `e_i(x, y) =
//!    λ_i / w` (up to a common factor), renormalised `λ_i = e_i / Σ e_j`: for an unclipped triangle `e_i = E_i /
//!    w_i`, its exact edge function opposite vertex `i` over that vertex's `w` (the snapped triangle's own
//!    barycentrics, so interpolation agrees with coverage); for a clipped one, the homogeneous plane equations of
//!    the unclipped triangle (Olano & Greer). The mode decides what they weight (nothing, vertex colours, or
//!    normals and positions) and a [`SurfaceShader`] turns the result into a colour.
//! 7. **write** (`pixel.rs`; the band driver `draw.rs` and its scheduler `schedule.rs`): non-finite channels become
//!    0 (NaN) or ±`f32::MAX` (infinities); the band is written into the image. Bands run in parallel on rayon's
//!    threads, which take them from one shared queue, heaviest first (by the number of triangles binned under
//!    each), so the threads finish together; every value depends only on the pixel and the triangle, and triangles
//!    are drawn in input order within a band, so the output is bit-identical for any thread count, any schedule and
//!    any band height. Each thread keeps its band scratch (z-buffer, ids, pieces, records) from frame to frame, so
//!    a frame allocates little beyond the bin lists.
//!
//! Clipping interpolates no attributes: a clipped vertex is a point of the original triangle, and the
//! homogeneous plane equations of the *original* triangle give its perspective-correct barycentrics everywhere
//! in the clipped polygon, which is exactly what interpolating the varyings at the clip vertices would give.
//!
//! # Files and their rules
//!
//! Besides the stages: `plan.rs` decides everything a frame simulates and runs ([`FramePlan`]) from the mode
//! (`shading.rs`, [`Shading`]), the lighting (`shader.rs`, [`SurfaceShader`]) and the lane width (`width.rs`,
//! [`Lanes`], [`LaneChoice`]); `draw.rs` drives the stages band by band; `lanes/` holds the AVX2 lane kernels
//! of binning and setup (hand-written eight-lane copies, not yet on the lane layer). This file
//! keeps the entry points, the options and the re-exports.
//! The rules (the first two checked by `.ci/raster-imports.sh`):
//!
//! - each file is one stage or one concept and imports the files it needs by name: no file names an item of
//!   this file (a `super::x` path names a module), and no two files import each other (the imports have no
//!   cycle);
//! - a lane kernel is called only by the stage that dispatches to it after the run-time check, and imports
//!   only the types it shares with that stage (`projected.rs`, `batch.rs`, `bin.rs`'s band lists,
//!   `coverage.rs`, `clip.rs`), never the stage;
//! - a kernel with lanes (the vertex stage, the resolves, the faceted table, the vertex colours, and the lighting they call) is
//!   written once, generic over the lane layer's [`F32s`], and entered through `wide::run` at the plan's width:
//!   the scalar path is the same kernel at width 1;
//! - every lane width gives the same image bit for bit, and a unit test lives in the file whose code it tests
//!   (shared scenes and helpers in `test_util.rs`).
//!
//! # Unsafe code
//!
//! The crate's `unsafe` code is in: the lane layer `src/wide/` (every AVX2 and AVX-512 intrinsic of the vertex
//! stage, the lighting, the resolves, the vertex colours, the faceted table and the 8-bit encode's gather in
//! `bucket8.rs`; its trampolines' calls after the run-time check; the unchecked loads, each with its `# Safety`);
//! outside the renderer, the GLB writer's view of `f32`/`u32` slices as their bytes (`export/gltf.rs`,
//! `memory_of`); and the calls to those loads in the group resolve
//! (`resolve.rs`, once the band's buffer lengths are asserted); the vertex arrays' uninitialised slots seen as
//! records of four `f32` (the layout asserted), and their `set_len` once every slot is written (`vertex.rs`); and,
//! not yet written over the lane layer, the AVX2 kernels of binning and setup (`lanes/classify8.rs`,
//! `lanes/bin8.rs`, `lanes/setup8.rs`: intrinsics, and loads at indices checked first), the stamp's and the hidden
//! test's unaligned loads and stores (`stamp.rs`), and the calls into them after the run-time checks (`bin.rs`,
//! `setup.rs`, `depth.rs`), with the `set_len` of the band lists (`bin.rs`) once every slot is written. Each
//! `unsafe` block says why it is sound (`// SAFETY:`).
//!
//! # Plugging in
//!
//! Lighting enters only through [`SurfaceShader`] ([`Lighting`] implements it by calling [`Lighting::shade`];
//! [`render`] uses [`PreparedLighting`], the same model with its per-frame constants computed once). Every
//! resolve lights a group of lanes at a time through [`SurfaceShader::shade_lanes`], generic over [`F32s`] (the
//! lane layer's `f32` lanes): a shader written over it runs in SIMD lanes at the frame's width, one that is not
//! is called lane by lane;
//! a shader specialised for one scene goes to [`render_with`], and [`render_into`] renders into an existing
//! image, reusing its buffer from frame to frame. [`FrameShading`] is the per-frame shade stage on
//! its own, for a renderer that finds visible surface points another way (a ray caster).

mod band;
mod batch;
mod bin;
mod clip;
mod coverage;
mod depth;
mod draw;
mod fragment;
mod interp;
mod lanes;
mod pixel;
mod plan;
mod projected;
mod resolve;
mod schedule;
mod setup;
mod shader;
mod shading;
mod stamp;
#[cfg(test)]
mod test_util;
mod vertex;
mod width;

use glam::Vec3;
use rayon::prelude::*;

use crate::camera::Camera;
use crate::image::Image;
use crate::mesh::Mesh;
use crate::shade::{Lighting, PreparedLighting};
use pixel::sanitize;

pub use crate::wide::{F32s, Mask};
pub use clip::GUARD_BAND;
pub use coverage::SUBPIXEL_BITS;
pub use fragment::FrameShading;
pub use interp::PerspectivePlanes;
pub use pixel::NO_TRIANGLE;
pub use plan::{Effect, FramePlan, Interpolate, Resolve, UNSEEN_LIGHT_MARGIN};
pub use shader::{LaneJob, LaneShader, SurfaceShader};
pub use shading::Shading;
pub use width::{LANES_ENV, LaneChoice, LaneError, LaneSource, Lanes};

/// Rows per band: the unit of parallel work and of triangle binning.
pub const BAND_ROWS: u32 = 32;

/// Largest width or height [`render`] draws ([`crate::limits::MAX_RASTER_SIZE`]: the largest image at 16 samples
/// per pixel); larger values are clamped. Keeps every fixed-point edge function far inside `i64`.
pub const MAX_DIMENSION: u32 = crate::limits::MAX_RASTER_SIZE;

/// Why [`RenderOptions`] cannot be rendered as given.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RenderError {
    /// Width or height is zero or above [`crate::limits::MAX_IMAGE_SIZE`].
    #[error("image size {width}x{height} is out of range: each side must be 1..={max}", max = crate::limits::MAX_IMAGE_SIZE)]
    Size {
        /// Requested width.
        width: u32,
        /// Requested height.
        height: u32,
    },
    /// The lane width asked for cannot be used.
    #[error(transparent)]
    Lanes(#[from] LaneError),
    /// The background colour has a NaN or infinite channel.
    #[error("background colour {0:?} is not finite")]
    Background(Vec3),
    /// The mesh is too small or too large (or too far from the origin) for the f32 camera and depth.
    #[error(
        "the mesh's size (radius {}, centre {}) is outside what the renderer's f32 camera and depth resolve ({:e} to {:e}): scale it",
        crate::echo::number_f32(*radius),
        crate::echo::number_f32(*center),
        MIN_SCALE,
        MAX_SCALE
    )]
    Scale {
        /// The enclosing sphere's radius.
        radius: f32,
        /// The largest coordinate of its centre, in magnitude.
        center: f32,
    },
}

/// The smallest mesh radius [`check_scale`] accepts: below it the camera's f32 lengths (squares of the
/// coordinates) underflow and nothing is drawn.
pub const MIN_SCALE: f32 = 1e-15;
/// The largest mesh radius and centre coordinate [`check_scale`] accepts: beyond it squared distances overflow.
pub const MAX_SCALE: f32 = 1e15;

/// Refuses a mesh [`render`] would draw as a blank image for its scale alone: its enclosing sphere's radius
/// below [`MIN_SCALE`] or above [`MAX_SCALE`], or a centre farther than [`MAX_SCALE`] from the origin. An empty
/// mesh passes.
pub fn check_scale(mesh: &Mesh) -> Result<(), RenderError> {
    // The sphere `scene::enclosing_sphere` frames (the box's middle, out to the farthest vertex), worked out
    // here in f64 so that the check itself cannot overflow.
    let Some((lo, hi)) = mesh.bounds() else {
        return Ok(());
    };
    let center = [0, 1, 2].map(|k| 0.5 * (f64::from(lo[k]) + f64::from(hi[k])));
    let radius = mesh
        .positions
        .iter()
        .map(|p| {
            (0..3)
                .map(|k| (f64::from(p[k]) - center[k]).powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .fold(0.0, f64::max) as f32;
    let c = center.iter().fold(0.0f64, |m, v| m.max(v.abs())) as f32;
    if (MIN_SCALE..=MAX_SCALE).contains(&radius) && c <= MAX_SCALE {
        Ok(())
    } else {
        Err(RenderError::Scale { radius, center: c })
    }
}

/// Per-render settings.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderOptions {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Background colour, linear RGB.
    pub background: Vec3,
    /// Shading mode.
    pub shading: Shading,
    /// The lane width of the kernels: the CPU's widest (or `REVOLVE_LANES`) by default; forcing one is for
    /// tests and measurements, and every width gives the same image.
    pub lanes: LaneChoice,
    /// Render through the general path ([`FramePlan::everything`]): every light and term simulated, one point
    /// at a time, as the reference the planned frame is measured and tested against.
    pub general: bool,
}

impl RenderOptions {
    /// Default image width.
    pub const DEFAULT_WIDTH: u32 = 800;
    /// Default image height.
    pub const DEFAULT_HEIGHT: u32 = 800;
    /// Default background: a dark neutral grey (linear 0.03, about sRGB 48/255) so silhouettes read clearly.
    pub const DEFAULT_BACKGROUND: Vec3 = Vec3::splat(0.03);

    /// Checks the options; [`render`] itself never fails (it clamps the size and sanitises the colour), so
    /// callers that want a clear error call this first.
    pub fn validate(&self) -> Result<(), RenderError> {
        let ok = |s: u32| (1..=crate::limits::MAX_IMAGE_SIZE).contains(&s);
        if !ok(self.width) || !ok(self.height) {
            return Err(RenderError::Size {
                width: self.width,
                height: self.height,
            });
        }
        if !self.background.is_finite() {
            return Err(RenderError::Background(self.background));
        }
        self.lanes.resolve()?;
        Ok(())
    }
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            width: Self::DEFAULT_WIDTH,
            height: Self::DEFAULT_HEIGHT,
            background: Self::DEFAULT_BACKGROUND,
            shading: Shading::Phong,
            lanes: LaneChoice::Auto,
            general: false,
        }
    }
}

/// What a render did, for labels and the benchmark's Mpixel/s.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RenderStats {
    /// Triangles submitted.
    pub triangles: usize,
    /// Triangles that reached the rasterizer after culling, clipping and the image-bounds test (a clipped
    /// triangle counts once however many pieces it became; one found hidden behind nearer triangles before it
    /// was set up in full counts too).
    pub triangles_drawn: usize,
    /// Pixels covered in the final image, each shaded exactly once.
    pub shaded_pixels: u64,
}

/// Renders `mesh` seen by `camera` under `lighting` into a linear-RGB image.
///
/// The frame is planned first ([`plan_frame`]: only the effects the scene calls for, the kernels for
/// them) and lit through [`PreparedLighting`] (the per-frame constants of `lighting` computed once), which
/// equals [`Lighting::shade`] up to float rounding; [`RenderOptions::general`] renders through the general path
/// instead.
///
/// Culls back faces when `mesh.closed`, otherwise draws two-sided with the normal flipped toward the viewer.
/// Never panics and never writes NaN. A camera inside a closed mesh sees only back faces, so it sees the
/// background. Sizes above [`MAX_DIMENSION`] are clamped; a zero size gives an empty image.
///
/// # Examples
///
/// ```
/// use revolve::{Profile, RevolveOptions, Scene, Shading, render, revolve};
///
/// let (mesh, _) = revolve(&Profile::parse("0 0\n1 0.5\n0 1\n")?, &RevolveOptions::default())?;
/// let mut scene = Scene::default();
/// (scene.image.width, scene.image.height) = (48, 32);
/// let (camera, lighting, mut options) = scene.resolve_mesh(&mesh); // framed on the mesh, default lights
/// options.shading = Shading::Gouraud;
/// let (image, stats) = render(&mesh, &camera, &lighting, &options);
/// assert_eq!(image.pixels.len(), 48 * 32);
/// assert!(stats.shaded_pixels > 0 && image.pixels.iter().flatten().all(|c| c.is_finite()));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn render(
    mesh: &Mesh,
    camera: &Camera,
    lighting: &Lighting,
    opts: &RenderOptions,
) -> (Image, RenderStats) {
    let mut image = Image {
        width: 0,
        height: 0,
        pixels: Vec::new(),
    };
    let stats = render_lit_into(&mut image, mesh, camera, lighting, opts);
    (image, stats)
}

/// [`render`] into an existing image, reusing its pixel buffer when it already has the options' size.
pub fn render_lit_into(
    image: &mut Image,
    mesh: &Mesh,
    camera: &Camera,
    lighting: &Lighting,
    opts: &RenderOptions,
) -> RenderStats {
    if opts.general {
        let plan = FramePlan::everything(mesh, camera, opts);
        return render_planned(image, mesh, camera, &General(lighting), &plan, opts, None);
    }
    let (width, height) = clamp_size(opts.width, opts.height);
    if width == 0 || height == 0 {
        let plan = FramePlan::for_shader(mesh, camera, &PreparedLighting::new(lighting), opts);
        return render_planned(image, mesh, camera, &General(lighting), &plan, opts, None);
    }
    let lanes = opts.lanes.resolve_or_cpu().0;
    let g = geometry(mesh, camera, width, height, lanes);
    let plan = FramePlan::with_geometry(mesh, camera, lighting, opts.shading, opts.lanes, &g);
    let prepared = PreparedLighting::new(&plan.lighting(lighting));
    render_planned(image, mesh, camera, &prepared, &plan, opts, Some(g))
}

/// The plan [`render`] follows for this frame (what `revolve render --explain` prints): the effects simulated
/// or skipped, with why, and the kernels that run. Bins the triangles to learn which are drawn.
pub fn plan_frame(
    mesh: &Mesh,
    camera: &Camera,
    lighting: &Lighting,
    opts: &RenderOptions,
) -> FramePlan {
    if opts.general {
        return FramePlan::everything(mesh, camera, opts);
    }
    let (width, height) = clamp_size(opts.width, opts.height);
    let g = geometry(mesh, camera, width, height, opts.lanes.resolve_or_cpu().0);
    FramePlan::with_geometry(mesh, camera, lighting, opts.shading, opts.lanes, &g)
}

impl FramePlan {
    /// The plan for any [`SurfaceShader`]: the kernels its needs allow (no effects are known beyond whether it
    /// needs the surface point).
    pub fn for_shader<S: SurfaceShader>(
        mesh: &Mesh,
        camera: &Camera,
        shader: &S,
        opts: &RenderOptions,
    ) -> FramePlan {
        FramePlan::planned(mesh, camera, shader, opts.shading, opts.lanes)
    }

    /// The general path: every light and term simulated, positions interpolated, lit one point at a time
    /// through [`Lighting::shade`] — what the planned frames must equal (to 1/255 in the 8-bit output).
    pub fn everything(mesh: &Mesh, camera: &Camera, opts: &RenderOptions) -> FramePlan {
        FramePlan::general(mesh, camera, opts.shading)
    }
}

/// The general path's shader: [`Lighting::shade`] one point at a time, with the surface point always
/// interpolated, whatever the scene needs.
struct General<'a>(&'a Lighting);

impl SurfaceShader for General<'_> {
    fn shade(&self, p: Vec3, n: Vec3) -> Vec3 {
        self.0.shade(p, n)
    }
}

/// [`render`] with any [`SurfaceShader`] in place of the general [`Lighting`] path (e.g. one specialised to
/// the terms a scene needs). The pipeline is monomorphised per shader.
pub fn render_with<S: SurfaceShader>(
    mesh: &Mesh,
    camera: &Camera,
    shader: &S,
    opts: &RenderOptions,
) -> (Image, RenderStats) {
    let mut image = Image {
        width: 0,
        height: 0,
        pixels: Vec::new(),
    };
    let stats = render_into(&mut image, mesh, camera, shader, opts);
    (image, stats)
}

/// [`render_with`] into an existing image, reusing its pixel buffer when it already has the options' size
/// (repeated frames: an animation, a viewer, a benchmark). The image takes the options' (clamped) size and
/// every pixel is written; the result is exactly [`render_with`]'s.
pub fn render_into<S: SurfaceShader>(
    image: &mut Image,
    mesh: &Mesh,
    camera: &Camera,
    shader: &S,
    opts: &RenderOptions,
) -> RenderStats {
    let plan = FramePlan::for_shader(mesh, camera, shader, opts);
    render_planned(image, mesh, camera, shader, &plan, opts, None)
}

/// Draws a frame as `plan` says: every stage reads its kernels and width from the plan. `binned` is the
/// frame's geometry when planning already made it (at the plan's width).
fn render_planned<'m, S: SurfaceShader>(
    image: &mut Image,
    mesh: &'m Mesh,
    camera: &Camera,
    shader: &S,
    plan: &FramePlan,
    opts: &RenderOptions,
    binned: Option<bin::Geometry<'m>>,
) -> RenderStats {
    let (width, height) = clamp_size(opts.width, opts.height);
    let background = sanitize(opts.background);
    let mut stats = RenderStats {
        triangles: mesh.triangle_count(),
        ..RenderStats::default()
    };
    let n = width as usize * height as usize;
    // A new buffer is filled with the background in parallel, and the bands then write only inside their
    // columns.
    let prefilled = image.pixels.len() != n;
    if prefilled {
        image.pixels = Vec::new();
        // Eight pixels per item, so that each is stored as three 32-byte moves (see `fill_pixels`).
        let mut groups = Vec::with_capacity(n.div_ceil(8));
        let group = std::hint::black_box([background.to_array(); 8]);
        groups.par_extend(rayon::iter::repeat_n(group, n.div_ceil(8)));
        let mut pixels = groups.into_flattened();
        pixels.truncate(n);
        image.pixels = pixels;
    }
    (image.width, image.height) = (width, height);
    if n == 0 {
        return stats;
    }
    // Never wider than the CPU runs, whatever the plan's fields say (the lane kernels need the instructions).
    let lanes = plan.lanes.min(Lanes::cpu());
    let mut geometry = binned.unwrap_or_else(|| geometry(mesh, camera, width, height, lanes));
    let unproject = interp::Unproject::new(camera, width, height);
    let shading = FrameShading::for_plan(mesh, shader, plan, lanes, unproject, &mut geometry);
    (stats.shaded_pixels, stats.triangles_drawn) = draw::render_bands(
        &geometry,
        &shading,
        plan.resolve,
        plan.resolve_lanes.min(lanes),
        width,
        background,
        prefilled,
        &mut image.pixels,
    );
    stats
}

/// Per-pixel coverage counts (row-major, `width * height`) of screen-space triangles given in pixel units
/// (x right, y down, pixel centres at `+0.5`), both windings, no depth test.
///
/// This is the rasterizer's own coverage path (snapping, guard-band clipping, edge functions, top-left rule,
/// bands) exposed for tests: a closed fan or a mesh with shared edges counts every covered pixel exactly once.
/// Triangles with a non-finite vertex or zero snapped area cover nothing.
pub fn coverage(width: u32, height: u32, triangles: &[[[f32; 2]; 3]]) -> Vec<u32> {
    let (width, height) = clamp_size(width, height);
    let mut counts = vec![0u32; width as usize * height as usize];
    if width == 0 || height == 0 {
        return counts;
    }
    let verts = vertex::from_screen(triangles, width, height);
    let indices: Vec<u32> = (0..verts.len() as u32).collect();
    let geometry = bin::bin_frame(
        verts,
        &indices,
        bin::Cull::None,
        width,
        height,
        BAND_ROWS,
        Lanes::cpu(),
    );
    draw::count_bands(&geometry, width, &mut counts);
    counts
}

/// Per-pixel coverage counts of `mesh` through `camera` (no depth test): how many triangles that survive the
/// render's culling and clipping cover each pixel. For a closed mesh (back faces culled) seen from outside every
/// pixel inside the silhouette is counted exactly once.
pub fn mesh_coverage(mesh: &Mesh, camera: &Camera, width: u32, height: u32) -> Vec<u32> {
    let (width, height) = clamp_size(width, height);
    let mut counts = vec![0u32; width as usize * height as usize];
    if width == 0 || height == 0 {
        return counts;
    }
    let geometry = geometry(mesh, camera, width, height, Lanes::cpu());
    draw::count_bands(&geometry, width, &mut counts);
    counts
}

/// The index of the mesh triangle visible at each pixel (row-major), or [`NO_TRIANGLE`]: the render's depth
/// pass on its own.
pub fn visibility(mesh: &Mesh, camera: &Camera, width: u32, height: u32) -> Vec<u32> {
    let (width, height) = clamp_size(width, height);
    let mut ids = vec![NO_TRIANGLE; width as usize * height as usize];
    if width == 0 || height == 0 {
        return ids;
    }
    let geometry = geometry(mesh, camera, width, height, Lanes::cpu());
    draw::visibility_bands(&geometry, width, &mut ids);
    ids
}

/// The vertex and setup stages (binning included), with back faces culled for closed meshes: what
/// [`render_into`] and the test entry points draw.
fn geometry<'a>(
    mesh: &'a Mesh,
    camera: &Camera,
    width: u32,
    height: u32,
    lanes: Lanes,
) -> bin::Geometry<'a> {
    let verts = vertex::project_mesh(mesh, camera, width, height, lanes);
    let cull = if mesh.closed {
        bin::Cull::Back
    } else {
        bin::Cull::None
    };
    bin::bin_frame(verts, &mesh.indices, cull, width, height, BAND_ROWS, lanes)
}

fn clamp_size(width: u32, height: u32) -> (u32, u32) {
    (width.min(MAX_DIMENSION), height.min(MAX_DIMENSION))
}
