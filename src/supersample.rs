//! Anti-aliasing by supersampling: render `k` times larger in each direction and average each `k × k` block.
//!
//! The rasterizer samples every pixel once, at its centre, so a silhouette or a crease is a staircase and a
//! feature thinner than a pixel comes and goes along its length. Rendering at `k·w × k·h` with the same camera
//! puts `k²` samples in each output pixel on a regular grid (at offsets `(i + ½)/k`), and their average is the
//! fraction of the pixel each surface covers, blended. The average is taken in linear light (the image's `f32`
//! values, before any sRGB encoding), which is how light from the two sides of an edge actually mixes.

use crate::camera::Camera;
use crate::image::Image;
use crate::mesh::Mesh;
use crate::raster::{self, MAX_DIMENSION, RenderOptions, RenderStats};
use crate::shade::Lighting;

/// The sample counts [`render_supersampled`] accepts: square grids of 1, 2, 3 or 4 samples a side.
pub const SAMPLES: [u32; 4] = [1, 4, 9, 16];

/// Why [`render_supersampled`] refused to render.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SupersampleError {
    /// The sample count is not one of [`SAMPLES`] (a square grid of 1 to 4 samples a side).
    #[error("{0} samples per pixel is not supported: expected 1, 4, 9 or 16")]
    Samples(u32),
    /// The enlarged frame would have a side above [`MAX_DIMENSION`].
    #[error(
        "a {width}x{height} image at {samples} samples per pixel renders at {render_width}x{render_height}, \
         above the largest side {MAX_DIMENSION}: use a smaller image or fewer samples"
    )]
    TooLarge {
        /// The image's width asked for.
        width: u32,
        /// The image's height asked for.
        height: u32,
        /// The samples per pixel asked for.
        samples: u32,
        /// The enlarged frame's width, `√samples · width`.
        render_width: u64,
        /// The enlarged frame's height, `√samples · height`.
        render_height: u64,
    },
}

/// Renders like [`raster::render`], with `samples` (one of [`SAMPLES`]) samples per pixel: the frame is drawn at
/// `k·width × k·height` (`k = √samples`) with the same camera and lighting, and each `k × k` block is averaged
/// in linear light into one pixel of a `width × height` image. One sample is exactly [`raster::render`].
///
/// The stats are the enlarged render's: `shaded_pixels` counts samples (up to `samples` per output pixel).
/// Errors name an unsupported `samples` value, or an enlarged side above [`MAX_DIMENSION`] (which
/// [`raster::render`] would silently clamp); the caller checks that `samples × width × height` pixels fit in
/// memory.
pub fn render_supersampled(
    mesh: &Mesh,
    camera: &Camera,
    lighting: &Lighting,
    opts: &RenderOptions,
    samples: u32,
) -> Result<(Image, RenderStats), SupersampleError> {
    let k = match samples {
        1 => 1,
        4 => 2,
        9 => 3,
        16 => 4,
        _ => return Err(SupersampleError::Samples(samples)),
    };
    let side = |s: u32| s.checked_mul(k).filter(|&n| n <= MAX_DIMENSION);
    let (Some(width), Some(height)) = (side(opts.width), side(opts.height)) else {
        return Err(SupersampleError::TooLarge {
            width: opts.width,
            height: opts.height,
            samples,
            render_width: u64::from(opts.width) * u64::from(k),
            render_height: u64::from(opts.height) * u64::from(k),
        });
    };
    if k == 1 {
        return Ok(raster::render(mesh, camera, lighting, opts));
    }
    let big_opts = RenderOptions {
        width,
        height,
        ..opts.clone()
    };
    let (big, stats) = raster::render(mesh, camera, lighting, &big_opts);
    Ok((downsample(&big, k), stats))
}

/// Averages each `k × k` block of `big` (whose sides are multiples of `k`) into one pixel, in `f64` so that a
/// block of one colour gives that colour back exactly.
fn downsample(big: &Image, k: u32) -> Image {
    let (w, h) = (big.width / k, big.height / k);
    let bw = big.width as usize;
    let (k, n) = (k as usize, f64::from(k * k));
    let mut pixels = Vec::with_capacity(w as usize * h as usize);
    for y in 0..h as usize {
        for x in 0..w as usize {
            let mut sum = [0.0f64; 3];
            for row in big.pixels[y * k * bw..(y * k + k) * bw].chunks_exact(bw) {
                for p in &row[x * k..x * k + k] {
                    for (s, &c) in sum.iter_mut().zip(p) {
                        *s += f64::from(c);
                    }
                }
            }
            pixels.push(sum.map(|s| (s / n) as f32));
        }
    }
    Image {
        width: w,
        height: h,
        pixels,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn downsample_averages_blocks_in_linear_light() {
        let big = Image {
            width: 4,
            height: 2,
            pixels: vec![
                [0.0; 3],
                [1.0; 3],
                [0.3, 0.6, 0.9],
                [0.3, 0.6, 0.9],
                [0.0; 3],
                [0.0; 3],
                [0.3, 0.6, 0.9],
                [0.3, 0.6, 0.9],
            ],
        };
        let small = downsample(&big, 2);
        assert_eq!((small.width, small.height), (2, 1));
        assert_eq!(
            small.pixels[0], [0.25; 3],
            "a quarter of full white, not its sRGB mean"
        );
        assert_eq!(
            small.pixels[1],
            [0.3, 0.6, 0.9],
            "one colour comes back exactly"
        );
    }

    #[test]
    fn unsupported_counts_and_oversized_images_are_errors() {
        let mesh = Mesh::default();
        let camera = Camera::framing(
            glam::Vec3::ZERO,
            1.0,
            crate::camera::Projection::Perspective { fov_y_deg: 35.0 },
        );
        let lighting = crate::scene::Scene::default().lighting(&camera);
        let opts = RenderOptions {
            width: 8,
            height: 8,
            ..RenderOptions::default()
        };
        for bad in [0, 2, 3, 8, 25] {
            let err = render_supersampled(&mesh, &camera, &lighting, &opts, bad).unwrap_err();
            assert_eq!(err, SupersampleError::Samples(bad));
            assert_eq!(
                err.to_string(),
                format!("{bad} samples per pixel is not supported: expected 1, 4, 9 or 16")
            );
        }
        let wide = RenderOptions {
            width: MAX_DIMENSION / 2 + 1,
            ..opts.clone()
        };
        let err = render_supersampled(&mesh, &camera, &lighting, &wide, 4).unwrap_err();
        let w = MAX_DIMENSION / 2 + 1;
        assert_eq!(
            err,
            SupersampleError::TooLarge {
                width: w,
                height: 8,
                samples: 4,
                render_width: 2 * u64::from(w),
                render_height: 16,
            }
        );
        assert_eq!(
            err.to_string(),
            format!(
                "a {w}x8 image at 4 samples per pixel renders at {}x16, above the largest side {MAX_DIMENSION}: \
                 use a smaller image or fewer samples",
                2 * w
            )
        );
        // A side whose enlargement overflows u32 is named in full.
        let huge = RenderOptions {
            width: u32::MAX,
            ..opts
        };
        let err = render_supersampled(&mesh, &camera, &lighting, &huge, 16).unwrap_err();
        assert!(
            matches!(err, SupersampleError::TooLarge { width: u32::MAX, render_width, .. } if render_width == 4 * u64::from(u32::MAX)),
            "{err:?}"
        );
        assert!(
            err.to_string()
                .contains(&format!("renders at {}x32", 4 * u64::from(u32::MAX))),
            "{err}"
        );
    }
}
