//! The reference image: an exact ray caster, independent of the rasterizer, that renders an [`ExactSurface`]
//! with the same camera, lighting and pixel conventions the rasterizer uses, so that a rasterized mesh can be
//! compared with the truth pixel by pixel.
//!
//! It shares with the rasterizer only what defines the picture: [`Camera`] (the very `f32` view-projection
//! matrix, inverted in `f64`), [`Lighting::shade`], [`Image`] and the size and background of
//! [`RenderOptions`]. Nothing of [`crate::raster`]'s pipeline (projection, snapping, coverage, depth test) is
//! used, so an error there cannot cancel itself out here.

use glam::{DMat4, DVec3};
use rayon::prelude::*;

use crate::camera::Camera;
use crate::exact::ExactSurface;
use crate::image::{Image, sanitize};
use crate::raster::RenderOptions;
use crate::shade::Lighting;

/// Largest width or height rendered; larger requests are clamped. The rasterizer's limit, so a reference
/// matches any render pixel for pixel.
const MAX_DIMENSION: u32 = crate::limits::MAX_RASTER_SIZE;

/// What the exact renderer produced: the image (linear RGB, same layout as the rasterizer's), which pixels the
/// surface covers, and the hit distance along the ray per pixel (`f64::INFINITY` where uncovered).
///
/// Why: besides the colours, a comparison with the rasterizer needs to know where the silhouette truly is
/// (`covered`, to tell edge pixels from shading differences) and how far the surface is (`depth`).
#[derive(Debug, Clone, PartialEq)]
pub struct ReferenceImage {
    /// The rendered image, linear RGB, row 0 at the top; the background where nothing is hit.
    pub image: Image,
    /// `width * height` flags, row-major: whether the pixel centre's ray hits a front face of the surface
    /// between the near and far planes.
    pub covered: Vec<bool>,
    /// `width * height` distances, row-major, in world units: from the ray's origin on the near plane (the
    /// near-plane point of the pixel centre) to the hit along the ray; `f64::INFINITY` where uncovered. For an
    /// orthographic camera this is the hit's view depth minus `near`; for a perspective camera the Euclidean
    /// distance from the near-plane point (not from the eye, and not the view-space z).
    pub depth: Vec<f64>,
}

/// Casts one ray through every pixel centre of `camera` for a width×height image, intersects the exact surface,
/// shades the hit with the exact normal through `lighting.shade` and leaves the background elsewhere.
///
/// Why: it is the exact image a perfect rasterizer of a perfect mesh would draw, under the same conventions as
/// [`crate::raster::render`], to measure the rasterizer's and the meshes' errors against.
///
/// The ray through pixel `(px, py)`: its centre `(px + ½, py + ½)`; NDC `x = 2(px + ½)/W − 1`,
/// `y = 1 − 2(py + ½)/H` (the inverse of the rasterizer's viewport transform); NDC `(x, y, 0)` and `(x, y, 1)`
/// unprojected with the `f64` inverse of `camera.view_projection(W as f32 / H as f32)` (the rasterizer's `f32`
/// matrix) give the near and far points, and the ray is `near + s·(far − near)` for `s` in `[0, 1]`: only hits
/// between the near and far planes count, as the rasterizer clips there. This holds for perspective and
/// orthographic cameras alike. Only front faces are hit ([`ExactSurface::intersect`]), as the rasterizer culls
/// a closed solid's back faces.
///
/// The colour is `lighting.shade(point, normal)` at the hit (`f32`), sanitised as the rasterizer's write stage
/// does (NaN → 0, ±∞ → ±`f32::MAX`); `opts.shading` is ignored (the exact normal is used everywhere). Sizes
/// above 2¹⁶ are clamped as the rasterizer clamps them; a zero size gives an empty image, and a camera whose
/// matrix cannot be inverted an image of background only. Rows are rendered in parallel, each pixel on its
/// own, so the result does not depend on the number of threads.
pub fn render_reference(
    surface: &ExactSurface,
    camera: &Camera,
    lighting: &Lighting,
    opts: &RenderOptions,
) -> ReferenceImage {
    let (width, height) = (
        opts.width.min(MAX_DIMENSION),
        opts.height.min(MAX_DIMENSION),
    );
    let background = sanitize(opts.background).to_array();
    let n = width as usize * height as usize;
    let mut out = ReferenceImage {
        image: Image::filled(width, height, background),
        covered: vec![false; n],
        depth: vec![f64::INFINITY; n],
    };
    if n == 0 {
        return out;
    }
    let view_projection = camera
        .view_projection(width as f32 / height as f32)
        .as_dmat4();
    let det = view_projection.determinant();
    if !(det.is_finite() && det != 0.0) {
        return out;
    }
    let inverse = view_projection.inverse();
    if !inverse.is_finite() {
        return out;
    }
    let w = width as usize;
    let (wf, hf) = (f64::from(width), f64::from(height));
    out.image
        .pixels
        .par_chunks_mut(w)
        .zip(out.covered.par_chunks_mut(w))
        .zip(out.depth.par_chunks_mut(w))
        .enumerate()
        .for_each(|(py, ((colors, covered), depth))| {
            let y = 1.0 - 2.0 * (py as f64 + 0.5) / hf;
            for (px, ((color, covered), depth)) in colors
                .iter_mut()
                .zip(covered.iter_mut())
                .zip(depth.iter_mut())
                .enumerate()
            {
                let x = 2.0 * (px as f64 + 0.5) / wf - 1.0;
                if let Some((c, d)) = trace(surface, lighting, &inverse, x, y) {
                    *color = c;
                    *covered = true;
                    *depth = d;
                }
            }
        });
    out
}

/// The colour and depth of the ray through NDC `(x, y)`, or `None` when it hits no front face between the near
/// and far planes.
fn trace(
    surface: &ExactSurface,
    lighting: &Lighting,
    inverse: &DMat4,
    x: f64,
    y: f64,
) -> Option<([f32; 3], f64)> {
    let near = inverse.project_point3(DVec3::new(x, y, 0.0));
    let far = inverse.project_point3(DVec3::new(x, y, 1.0));
    let dir = far - near;
    let hit = surface.intersect(near, dir, 0.0, 1.0)?;
    let color = sanitize(lighting.shade(hit.point.as_vec3(), hit.normal.as_vec3()));
    let depth = hit.t * dir.length();
    Some((
        color.to_array(),
        if depth.is_finite() { depth } else { f64::MAX },
    ))
}
