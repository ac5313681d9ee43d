//! Error metrics: how far a rendered image is from the exact [`reference`](crate::reference) image, and how far
//! a mesh is from the exact surface it approximates. The accuracy study ([`crate::accuracy`]) reports these
//! beside the time each case took.
//!
//! **Image error** is counted in 8-bit sRGB steps, the unit a viewer of the PNG sees: each channel of both
//! images is encoded as `render` encodes it ([`srgb8`]) and the absolute difference of the two levels is one
//! sample. It is taken only over *interior* pixels ([`interior_mask`]): those both images cover and that lie more
//! than a margin from every silhouette of either image (outline or depth jump), so that a silhouette's position,
//! which [`silhouette_disagreement`] counts separately, does not swamp the shading error.
//!
//! **Mesh error** compares a mesh with an [`ExactSurface`]: the angle of each vertex normal from the exact normal
//! there ([`normal_error`]), and the largest distance of the mesh from the surface ([`surface_distance`]).

use glam::DVec3;
use rayon::prelude::*;

use crate::camera::{Camera, Projection};
use crate::exact::ExactSurface;
use crate::image::{Image, srgb8};
use crate::mesh::Mesh;
use crate::reference::ReferenceImage;

/// Default silhouette margin of [`interior_mask`], in pixels: a pixel within this Chebyshev distance of a
/// silhouette is not interior. Two pixels keep the one-pixel rim where a mesh's outline may differ from the
/// exact one, and its neighbour, out of the shading error.
pub const DEFAULT_SILHOUETTE_MARGIN: u32 = 2;

/// A depth jump between neighbouring reference pixels larger than this many pixel footprints is a silhouette
/// inside the object (a torus's inner rim hiding the far side). A smooth surface tilted by angle `α` from the
/// image plane changes depth by `tan α` footprints per pixel; 25 is `tan 87.7°`, so only the last fraction of a
/// pixel before a contour counts as a jump.
pub const DEPTH_JUMP_FOOTPRINTS: f64 = 25.0;

/// The image error of a render against the reference, in 8-bit sRGB steps (see the module docs).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ImageError {
    /// Interior pixels compared.
    pub pixels: usize,
    /// Root mean square of the per-channel differences over the interior pixels.
    pub rmse: f64,
    /// The largest per-channel difference over the interior pixels.
    pub max: f64,
    /// The 99th percentile of the per-channel differences over the interior pixels.
    pub p99: f64,
    /// The fraction of interior pixels whose every channel is within one step.
    pub within_one_step: f64,
    /// Pixels covered by one image only ([`silhouette_disagreement`]).
    pub silhouette_px: usize,
    /// The largest channel difference at the reference's highlight peak ([`highlight_peak`]), or 0 when the
    /// reference covers nothing.
    pub highlight_error: f64,
}

/// The world size of one pixel at `depth` along a ray from the near plane (the reference's depth): for a
/// perspective camera the visible height at distance `near + depth` over the image height, for an orthographic
/// one the view height over the image height.
fn pixel_footprint(camera: &Camera, height: u32, depth: f64) -> f64 {
    let h = f64::from(height.max(1));
    match camera.projection {
        Projection::Perspective { fov_y_deg } => {
            (f64::from(camera.near) + depth) * 2.0 * (0.5 * f64::from(fov_y_deg).to_radians()).tan()
                / h
        }
        Projection::Orthographic { height: view } => f64::from(view) / h,
    }
}

/// Which pixels are *interior*: covered by both the reference and the mesh (`mesh_covered`, row-major), and
/// with no silhouette of either within `margin` pixels (Chebyshev distance). A silhouette pixel is one covered
/// by an image next to one it does not cover (4-neighbours), or a reference pixel whose depth differs from a
/// covered neighbour's by more than [`DEPTH_JUMP_FOOTPRINTS`] pixel footprints.
pub fn interior_mask(
    reference: &ReferenceImage,
    mesh_covered: &[bool],
    camera: &Camera,
    margin: u32,
) -> Vec<bool> {
    let (w, h) = (
        reference.image.width as usize,
        reference.image.height as usize,
    );
    let n = w * h;
    let covered = |i: usize| reference.covered[i] && mesh_covered[i];
    // Edge pixels of either image.
    let edge: Vec<bool> = (0..n)
        .into_par_iter()
        .map(|i| {
            let (x, y) = (i % w, i / w);
            let mut neighbours = [None; 4];
            if x > 0 {
                neighbours[0] = Some(i - 1);
            }
            if x + 1 < w {
                neighbours[1] = Some(i + 1);
            }
            if y > 0 {
                neighbours[2] = Some(i - w);
            }
            if y + 1 < h {
                neighbours[3] = Some(i + w);
            }
            let outline = |c: &dyn Fn(usize) -> bool| {
                c(i) && (neighbours.iter().any(|q| q.is_none_or(|q| !c(q))))
            };
            let reference_covers = |j: usize| reference.covered[j];
            let mesh_covers = |j: usize| mesh_covered[j];
            if outline(&reference_covers) || outline(&mesh_covers) {
                return true;
            }
            if !reference.covered[i] {
                return false;
            }
            let limit =
                DEPTH_JUMP_FOOTPRINTS * pixel_footprint(camera, h as u32, reference.depth[i]);
            neighbours.iter().flatten().any(|&q| {
                reference.covered[q] && (reference.depth[q] - reference.depth[i]).abs() > limit
            })
        })
        .collect();
    // Distance to the nearest edge, by a separable max filter: a pixel is interior when no edge lies in the
    // (2·margin + 1)² window around it.
    let m = margin as usize;
    let mut near_rows = vec![false; n];
    near_rows
        .par_chunks_mut(w.max(1))
        .enumerate()
        .for_each(|(y, row)| {
            for (x, out) in row.iter_mut().enumerate() {
                let lo = x.saturating_sub(m);
                let hi = (x + m).min(w - 1);
                *out = (lo..=hi).any(|k| edge[y * w + k]);
            }
        });
    (0..n)
        .into_par_iter()
        .map(|i| {
            let (x, y) = (i % w, i / w);
            let lo = y.saturating_sub(m);
            let hi = (y + m).min(h - 1);
            covered(i) && !(lo..=hi).any(|k| near_rows[k * w + x])
        })
        .collect()
}

/// Pixels covered by exactly one of the two images: how far the mesh's outline is from the exact one.
pub fn silhouette_disagreement(reference: &ReferenceImage, mesh_covered: &[bool]) -> usize {
    reference
        .covered
        .iter()
        .zip(mesh_covered)
        .filter(|(a, b)| a != b)
        .count()
}

/// The reference's highlight peak: the covered pixel whose linear colour has the largest channel sum (the
/// first in row order among equals), or `None` when the reference covers nothing.
pub fn highlight_peak(reference: &ReferenceImage) -> Option<usize> {
    let mut best: Option<(usize, f32)> = None;
    for (i, (c, &covered)) in reference
        .image
        .pixels
        .iter()
        .zip(&reference.covered)
        .enumerate()
    {
        let sum = c[0] + c[1] + c[2];
        if covered && best.is_none_or(|(_, b)| sum > b) {
            best = Some((i, sum));
        }
    }
    best.map(|(i, _)| i)
}

/// The per-channel differences of pixel `i`, in 8-bit sRGB steps.
fn steps(a: &Image, b: &Image, i: usize) -> [u8; 3] {
    let (p, q) = (a.pixels[i], b.pixels[i]);
    [0, 1, 2].map(|c| srgb8(p[c]).abs_diff(srgb8(q[c])))
}

/// The per-pixel error of `render` against `reference`: the largest channel difference in 8-bit sRGB steps,
/// row-major (the heat map's value).
pub fn error_steps(reference: &ReferenceImage, render: &Image) -> Vec<u8> {
    (0..reference.image.pixels.len())
        .into_par_iter()
        .map(|i| {
            steps(&reference.image, render, i)
                .into_iter()
                .max()
                .unwrap_or(0)
        })
        .collect()
}

/// The image error of `render` (the same size as the reference) against `reference` over the `interior` pixels
/// ([`interior_mask`]), with the silhouette disagreement of `mesh_covered` and the error at the highlight peak.
pub fn image_error(
    reference: &ReferenceImage,
    render: &Image,
    mesh_covered: &[bool],
    interior: &[bool],
) -> ImageError {
    // A histogram of the per-channel differences (0 … 255 steps) gives the mean, the maximum and the percentile
    // exactly, in one pass.
    let histogram = (0..interior.len())
        .into_par_iter()
        .filter(|&i| interior[i])
        .fold(
            || [0u64; 256],
            |mut hist, i| {
                for d in steps(&reference.image, render, i) {
                    hist[d as usize] += 1;
                }
                hist
            },
        )
        .reduce(
            || [0u64; 256],
            |mut a, b| {
                for (x, y) in a.iter_mut().zip(b) {
                    *x += y;
                }
                a
            },
        );
    let pixels = interior.iter().filter(|&&b| b).count();
    let within = (0..interior.len())
        .into_par_iter()
        .filter(|&i| interior[i] && steps(&reference.image, render, i).iter().all(|&d| d <= 1))
        .count();
    let samples: u64 = histogram.iter().sum();
    let (rmse, max, p99) = if samples == 0 {
        (0.0, 0.0, 0.0)
    } else {
        let sum_sq: f64 = histogram
            .iter()
            .enumerate()
            .map(|(d, &k)| (d * d) as f64 * k as f64)
            .sum();
        let max = histogram.iter().rposition(|&k| k > 0).unwrap_or(0);
        // The smallest level with at least 99% of the samples at or below it.
        let target = (0.99 * samples as f64).ceil() as u64;
        let mut running = 0;
        let p99 = histogram
            .iter()
            .position(|&k| {
                running += k;
                running >= target
            })
            .unwrap_or(max);
        ((sum_sq / samples as f64).sqrt(), max as f64, p99 as f64)
    };
    let highlight_error = highlight_peak(reference).map_or(0.0, |i| {
        f64::from(
            steps(&reference.image, render, i)
                .into_iter()
                .max()
                .unwrap_or(0),
        )
    });
    ImageError {
        pixels,
        rmse,
        max,
        p99,
        within_one_step: if pixels == 0 {
            1.0
        } else {
            within as f64 / pixels as f64
        },
        silhouette_px: silhouette_disagreement(reference, mesh_covered),
        highlight_error,
    }
}

/// The angle of a mesh's vertex normals from the exact surface's normals, in degrees.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct NormalError {
    /// The largest angle over every vertex.
    pub max_deg: f64,
    /// The mean angle over every vertex.
    pub mean_deg: f64,
}

/// How near a vertex must lie to a part of the surface (relative to the surface's size) for that part's normal
/// to count at it: the mesh stores `f32` positions, which lie up to a few 1e-8 of the size off the surface, and
/// a crease vertex (a cylinder's rim) belongs to both parts that meet there.
pub const VERTEX_ON_PART: f64 = 1e-6;

/// The angle between each vertex normal of `mesh` and the exact normal of `surface` at the vertex (for a vertex
/// on a crease, the nearer of the parts' normals: a split crease vertex is measured against its own part).
pub fn normal_error(mesh: &Mesh, surface: &ExactSurface) -> NormalError {
    let size = surface.bounding_sphere().1;
    let n = mesh.vertex_count();
    if n == 0 {
        return NormalError::default();
    }
    let (max, sum) = (0..n)
        .into_par_iter()
        .map(|i| {
            let p = DVec3::from(mesh.positions[i].map(f64::from));
            let normal = DVec3::from(mesh.normals[i].map(f64::from));
            surface
                .normal_angle_within(p, normal, VERTEX_ON_PART * size)
                .to_degrees()
        })
        .fold(|| (0.0f64, 0.0f64), |(m, s), a| (m.max(a), s + a))
        .reduce(|| (0.0, 0.0), |(m1, s1), (m2, s2)| (m1.max(m2), s1 + s2));
    NormalError {
        max_deg: max,
        mean_deg: sum / n as f64,
    }
}

/// The largest distance of `mesh` from `surface`, in the surface's units (the chord error against the exact
/// surface: the polyline's sag from the curve and the rings' sag between segments together). Each triangle is
/// sampled where a flat triangle whose corners lie on a curved surface lies farthest from it: its three edge
/// midpoints (a chord sags most at its middle), its centroid, and its circumcentre clamped into the triangle
/// (the deepest point under a sphere through its corners: exact for a sphere, close on the other shapes).
pub fn surface_distance(mesh: &Mesh, surface: &ExactSurface) -> f64 {
    (0..mesh.triangle_count())
        .into_par_iter()
        .map(|t| {
            let [a, b, c] = mesh
                .triangle(t)
                .map(|v| DVec3::from(mesh.positions[v as usize].map(f64::from)));
            [
                (a + b) * 0.5,
                (b + c) * 0.5,
                (c + a) * 0.5,
                (a + b + c) / 3.0,
                clamped_circumcentre(a, b, c),
            ]
            .into_iter()
            .map(|p| surface.distance(p))
            .fold(0.0, f64::max)
        })
        .reduce(|| 0.0, f64::max)
}

/// The circumcentre of triangle `abc`, or, when it lies outside the triangle, the nearest point of the
/// triangle's edges to it; the centroid for a degenerate triangle.
fn clamped_circumcentre(a: DVec3, b: DVec3, c: DVec3) -> DVec3 {
    let (u, v) = (b - a, c - a);
    let w = u.cross(v);
    let w2 = w.length_squared();
    if w2.is_nan() || w2 <= 0.0 {
        return (a + b + c) / 3.0;
    }
    let centre =
        a + (u.length_squared() * v.cross(w) + v.length_squared() * w.cross(u)) / (2.0 * w2);
    // Inside when the centre is on the inner side of every edge.
    let inside = [(a, b), (b, c), (c, a)]
        .iter()
        .all(|&(p, q)| (q - p).cross(centre - p).dot(w) >= 0.0);
    if inside {
        return centre;
    }
    let nearest_on = |p: DVec3, q: DVec3| {
        let d = q - p;
        let t = ((centre - p).dot(d) / d.length_squared()).clamp(0.0, 1.0);
        p + d * t
    };
    [nearest_on(a, b), nearest_on(b, c), nearest_on(c, a)]
        .into_iter()
        .min_by(|x, y| {
            x.distance_squared(centre)
                .total_cmp(&y.distance_squared(centre))
        })
        .unwrap_or(centre)
}

/// Which pixels `mesh` covers in a `width`×`height` render by `camera` (row-major): the rasterizer's own depth
/// pass, with back faces culled for a closed mesh exactly as [`crate::raster::render`] culls them.
pub fn mesh_coverage(mesh: &Mesh, camera: &Camera, width: u32, height: u32) -> Vec<bool> {
    crate::raster::visibility(mesh, camera, width, height)
        .into_iter()
        .map(|t| t != crate::raster::NO_TRIANGLE)
        .collect()
}
