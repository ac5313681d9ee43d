//! revolve: surfaces of revolution from 2D profile curves.
//!
//! Data flows one way:
//!
//! ```text
//! text ──parse──▶ Profile ──tangents──▶ in-plane normals ──revolve──▶ Mesh ──┬──▶ export::{gltf, obj}
//!                                                                           └──▶ render (Scene, Lighting) ──▶ Image ──▶ PNG
//! ```
//!
//! ```
//! use revolve::{Estimator, Profile, RevolveOptions, Scene, Shading, render, revolve};
//!
//! // A profile: one `x y` point per line, x the radius, y the height (or `Profile::load(path)`).
//! let profile = Profile::parse("0 0\n1 0.5\n0 1\n")?;
//! let opts = RevolveOptions::default().with_segments(128).with_estimator(Estimator::Weighted);
//! let (mesh, report) = revolve(&profile, &opts)?; // mesh: positions, normals, uvs, indices
//! assert_eq!(report.segments, 128);
//!
//! // glTF binary into any `Write` (`revolve::export::save(&mesh, path)` picks the format by extension).
//! let mut glb = Vec::new();
//! revolve::export::gltf::write_glb(&mesh, &mut glb)?;
//!
//! // The CLI's default camera, lights and options for this mesh, at 64 × 64, in Phong shading.
//! let mut scene = Scene::default();
//! (scene.image.width, scene.image.height) = (64, 64);
//! let (camera, lighting, mut options) = scene.resolve_mesh(&mesh);
//! options.shading = Shading::Phong;
//! let (image, _stats) = render(&mesh, &camera, &lighting, &options); // linear RGB
//! assert_eq!((image.width, image.height), (64, 64));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! # The surface
//!
//! The pipeline's types and functions are re-exported here, at the crate root, and their modules are private:
//! a profile ([`Profile`], [`Shape`], [`Profile::parse`], [`Profile::load`]), the revolution ([`revolve()`],
//! [`RevolveOptions`], [`RevolveReport`]), the [`Mesh`], tangent [`Estimator`]s, and the renderer's inputs and
//! output ([`Scene`], [`Camera`], [`Lighting`], [`Material`], [`Light`], [`render`], [`RenderOptions`],
//! [`Shading`], [`Image`]) with the side-by-side [`compare`](fn@compare) image. Each step has its own error
//! type ([`ProfileError`], [`ShapeError`], [`RevolveError`], [`SceneError`], [`RenderError`], [`CompareError`],
//! and [`ManifoldError`] for a mesh that is not a closed manifold; a name that is none of a set's is an
//! [`UnknownName`], and an SVG chart the plotting backend could not draw a [`PlotError`]), and parsers name
//! where a problem is with one [`Location`].
//!
//! Modules stay public where they are a namespace of their own, whose items read best with the module's name
//! in front (`export::gltf::write_glb`, `tolerance::chord_error`) or are too specialised for the root:
//!
//! - [`export`]: glTF 2.0 (`.gltf`/`.glb`) and OBJ writers that take `&Mesh` and any `Write`, and [`export::save`].
//! - [`import`]: reading glTF and OBJ meshes back (to render them, or to check the writers).
//! - [`tolerance`]: accuracy as a parameter: the segment (and shape point) count that meets a chord or
//!   normal-error bound.
//! - [`tangent`]: the tangent estimators' building blocks (point tangents, crease and corner rules).
//! - [`scene`]: the scene file's schema: its defaults and limits (`scene::DEFAULT_*`, `scene::MAX_*`) and its
//!   tables.
//! - [`framing`]: a scene turned into a camera, lights and render options for one mesh (the camera from its
//!   bounding sphere, the default light rig placed relative to that camera).
//! - [`raster`]: the renderer beyond [`render`]: frame plans, lane widths, plug-in [`SurfaceShader`]s,
//!   coverage and visibility buffers.
//! - [`compare`](mod@compare): the comparison image's layout (panel sizes, canvas, rows).
//! - [`scanline`], [`supersample`], [`wireframe`], [`normals_plot`], [`terms`], [`vary`], [`sheet`]: lecture
//!   aids on top of the renderer: the intensity along a row and its derivative as an SVG (Mach bands),
//!   anti-aliasing by supersampling, visible triangle edges over a render, profile normals as an SVG, the
//!   lighting equation's terms one image each, parameter sweeps, and the labelled image sheets they share.
//! - [`exact`], [`reference`](mod@reference), [`metrics`], [`accuracy`]: the built-in shapes' exact surfaces (ray
//!   intersection, normals, distances in `f64`), an exact ray-cast reference image independent of the
//!   rasterizer, image and mesh error against them, and the study that sets errors beside times
//!   (`revolve accuracy`).
//! - [`limits`], [`output`], [`echo`]: what a run may use (memory, input sizes, the one image-size limit),
//!   atomic file output, and user text and numbers as error messages show them.
//!
//! # What the library reads
//!
//! Files only where a function takes a path ([`Profile::load`], [`Scene::load`], [`import`]'s readers,
//! [`export::save`], [`Image::save_png`], [`accuracy::write_study`]); everything else takes text, a [`Mesh`] or
//! any `Write`. Its one read of the operating system is the memory probe, [`limits::memory_limit`] (Linux's
//! `/proc/meminfo`, the cgroup's limit and `RLIMIT_AS`), which [`revolve()`] consults before allocating a large
//! mesh. The renderer also reads the `REVOLVE_LANES` environment variable and the CPU's features when its lane
//! width is left on auto.
//!
//! Conventions (y up, right-handed, CCW seen from outside, outside to the right of the profile's direction of
//! travel) are those of `docs/conventions.md` (cited as "SPEC §N") and are restated where they matter.

pub mod accuracy;
mod camera;
pub mod compare;
mod cutface;
pub mod echo;
pub mod exact;
pub mod export;
pub mod framing;
mod image;
pub mod import;
pub mod limits;
mod location;
mod mesh;
pub mod metrics;
mod names;
pub mod normals_plot;
pub mod output;
mod plot;
mod profile;
pub mod raster;
pub mod reference;
mod revolve;
pub mod scanline;
pub mod scene;
mod shade;
pub mod sheet;
pub mod supersample;
pub mod tangent;
pub mod terms;
mod text;
pub mod tolerance;
pub mod vary;
mod wide;
pub mod wireframe;

pub use camera::{Camera, Projection};
pub use compare::{CompareError, CompareOptions, PanelReport, compare, compare_with_report};
pub use image::{Image, PngCompression, srgb_decode, srgb_encode, srgb8};
pub use location::Location;
pub use mesh::{ManifoldError, Mesh};
pub use names::UnknownName;
pub use plot::PlotError;
pub use profile::{Prepared, Profile, ProfileError, Shape, ShapeError};
pub use raster::{
    RenderError, RenderOptions, RenderStats, Shading, SurfaceShader, render, render_with,
};
pub use revolve::{RevolveError, RevolveOptions, RevolveReport, revolve};
pub use scene::{Scene, SceneError, View};
pub use shade::{
    HALF_VECTOR_EPSILON, Light, LightKind, Lighting, Material, PreparedLighting, Viewer,
    specular_power,
};
pub use tangent::Estimator;
