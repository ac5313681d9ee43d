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
) -> Result<(Image, RenderStats), String> {
    let k = match samples {
        1 => 1,
        4 => 2,
        9 => 3,
        16 => 4,
        _ => {
            return Err(format!(
                "{samples} samples per pixel is not supported: expected 1, 4, 9 or 16"
            ));
        }
    };
    let side = |s: u32| s.checked_mul(k).filter(|&n| n <= MAX_DIMENSION);
    let (Some(width), Some(height)) = (side(opts.width), side(opts.height)) else {
        return Err(format!(
            "a {}x{} image at {samples} samples per pixel renders at {}x{}, above the largest side {MAX_DIMENSION}: \
             use a smaller image or fewer samples",
            opts.width,
            opts.height,
            u64::from(opts.width) * u64::from(k),
            u64::from(opts.height) * u64::from(k),
        ));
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
            assert!(err.contains(&format!("{bad} samples")), "{err}");
            assert!(err.contains("1, 4, 9 or 16"), "{err}");
        }
        let wide = RenderOptions {
            width: MAX_DIMENSION / 2 + 1,
            ..opts.clone()
        };
        let err = render_supersampled(&mesh, &camera, &lighting, &wide, 4).unwrap_err();
        assert!(err.contains(&MAX_DIMENSION.to_string()), "{err}");
        let huge = RenderOptions {
            width: u32::MAX,
            ..opts
        };
        assert!(render_supersampled(&mesh, &camera, &lighting, &huge, 16).is_err());
    }
}
