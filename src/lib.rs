//! revolve: surfaces of revolution from 2D profile curves.
//!
//! Data flows one way:
//!
//! ```text
//! text ──parse──▶ Profile ──tangent──▶ in-plane normals ──revolve──▶ Mesh ──┬──▶ export::{gltf, obj}
//!                                                                          └──▶ raster (+ shade, scene) ──▶ Image ──▶ PNG
//! ```
//!
//! - [`profile`]: the profile curve, its text format, validation, merging and orientation.
//! - [`tangent`]: tangent estimators (forward, central, weighted, analytic) and in-plane normals.
//! - [`revolve`](mod@revolve): sweeping the profile about +y into a [`Mesh`], with poles, seams, creases, caps and cut faces.
//! - [`mesh`]: the plain output buffer and its structural checks.
//! - [`tolerance`]: accuracy as a parameter: the segment (and shape point) count that meets a chord or normal-error bound.
//! - [`export`]: glTF 2.0 (`.gltf`/`.glb`) and OBJ writers that take `&Mesh` and any `Write`.
//! - [`camera`], [`shade`], [`raster`], [`scene`], [`image`], [`compare`]: the software renderer
//!   ([`text`]: the bitmap font for the comparison image's labels).
//! - [`scanline`], [`supersample`], [`wireframe`]: lecture aids on top of the renderer's public API: the
//!   intensity along a row and its derivative as an SVG (Mach bands), anti-aliasing by supersampling, and the
//!   visible triangle edges drawn over a render.
//! - [`exact`], [`reference`](mod@reference): the built-in shapes' exact surfaces (ray intersection, normals, distances in
//!   `f64`) and an exact ray-cast reference image, independent of the rasterizer, to measure meshes and the
//!   rasterizer against.
//! - [`metrics`], [`accuracy`]: image and mesh error against those references, and the study that sets them
//!   beside the time each case took (`revolve accuracy`).
//! - [`limits`], [`output`], [`echo`]: what a run may use (memory, input sizes), atomic file output, and user text
//!   and numbers as error messages show them.
//!
//! Conventions (y up, right-handed, CCW seen from outside, outside to the right of the profile's direction of
//! travel) are those of `docs/conventions.md` (cited as "SPEC §N") and are restated where they matter.

pub mod accuracy;
pub mod camera;
pub mod compare;
mod cutface;
pub mod echo;
pub mod exact;
pub mod export;
pub mod image;
pub mod import;
pub mod limits;
pub mod mesh;
pub mod metrics;
pub mod normals_plot;
pub mod output;
pub mod profile;
pub mod raster;
pub mod reference;
pub mod revolve;
pub mod scanline;
pub mod scene;
pub mod shade;
pub mod sheet;
pub mod supersample;
pub mod tangent;
pub mod terms;
pub mod text;
pub mod tolerance;
pub mod vary;
mod wide;
pub mod wireframe;

pub use mesh::Mesh;
