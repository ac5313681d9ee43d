//! Wireframe overlay: the visible triangle edges of a render, drawn one pixel wide over it.
//!
//! The edges are found in image space, not by drawing lines: [`raster::visibility`] gives the triangle the
//! render shows at each pixel, and an edge runs wherever two neighbouring pixels show different triangles (or a
//! triangle and the background: the silhouette). So the overlay marks exactly the edges the render draws, with
//! hidden edges left out and no depth fighting between lines and surface. The cost is the render's own
//! sampling: a triangle that covers no pixel centre leaves no trace, and one a pixel or two thin is painted
//! whole.

use crate::camera::Camera;
use crate::image::Image;
use crate::mesh::Mesh;
use crate::raster::{self, NO_TRIANGLE};

/// Paints the visible triangle edges of `mesh`, seen by `camera`, into `img` in the linear colour `color`.
///
/// `img` should be the render of `mesh` by `camera` at its size (any image of that size works: the edges are
/// computed from the mesh, not read from the pixels). For each pair of horizontally or vertically adjacent
/// pixels that show different triangles, one pixel is painted: the left (upper) one when it shows a triangle,
/// otherwise the right (lower) one. So a shared edge is one pixel wide, the silhouette is drawn on the
/// object's outermost pixels, and the background is never painted. The painted pixels are those
/// [`edge_pixels`] returns.
pub fn overlay_wireframe(img: &mut Image, mesh: &Mesh, camera: &Camera, color: [f32; 3]) {
    let ids = raster::visibility(mesh, camera, img.width, img.height);
    if ids.len() != img.pixels.len() {
        // A size the rasterizer clamps (above `MAX_DIMENSION`) has no pixel-for-pixel visibility.
        return;
    }
    for (p, edge) in img.pixels.iter_mut().zip(edge_pixels(&ids, img.width)) {
        if edge {
            *p = color;
        }
    }
}

/// Which pixels of a visibility buffer (`ids`, row-major, `width` pixels a row, [`NO_TRIANGLE`] for the
/// background; as [`raster::visibility`] gives it) lie on an edge, by the rule of [`overlay_wireframe`]: of two
/// 4-neighbours with different ids, the left or upper one if it shows a triangle, else the other. No background
/// pixel is ever marked.
pub fn edge_pixels(ids: &[u32], width: u32) -> Vec<bool> {
    let w = width as usize;
    let mut edge = vec![false; ids.len()];
    if w == 0 {
        return edge;
    }
    for i in 0..ids.len() {
        let right = (i % w + 1 < w).then_some(i + 1);
        let below = (i + w < ids.len()).then_some(i + w);
        for j in [right, below].into_iter().flatten() {
            if ids[i] != ids[j] {
                let k = if ids[i] != NO_TRIANGLE { i } else { j };
                edge[k] = true;
            }
        }
    }
    edge
}

#[cfg(test)]
mod tests {
    use super::*;

    const N: u32 = NO_TRIANGLE;

    #[test]
    fn edge_pixels_mark_one_side_of_each_boundary_and_never_the_background() {
        // Two triangles side by side (0 | 1) on a background border.
        #[rustfmt::skip]
        let ids = [
            N, N, N, N, N,
            N, 0, 0, 1, N,
            N, 0, 0, 1, N,
            N, N, N, N, N,
        ];
        let e = edge_pixels(&ids, 5);
        #[rustfmt::skip]
        let want = [
            false, false, false, false, false,
            false, true,  true,  true,  false,
            false, true,  true,  true,  false,
            false, false, false, false, false,
        ];
        assert_eq!(e, want);
        // One triangle filling the image has no edge; an empty buffer has none either.
        assert!(edge_pixels(&[3; 12], 4).iter().all(|&b| !b));
        assert!(edge_pixels(&[], 0).is_empty());
        // Interior boundary between 0 and 1 only: the left pixel of the pair is marked.
        let e = edge_pixels(&[0, 0, 1, 1], 4);
        assert_eq!(e, [false, true, false, false]);
    }
}
