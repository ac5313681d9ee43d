//! The output buffer: a plain indexed triangle mesh, and the checks that tests and the CLI run on it.
//!
//! A [`Mesh`] is what [`crate::revolve`] produces and what the exporters and the rasterizer consume (by
//! reference). Geometry is computed in f64 and stored here as f32, the precision of every output file.
//!
//! Conventions (SPEC §2, §4): triangles wind counter-clockwise seen from outside, every vertex normal has
//! length 1 ± 1e-6 and lies on the outer side of each triangle that uses it, nothing is NaN or infinite.

use std::collections::HashMap;

use glam::Vec3;

/// Why a mesh is not a closed, consistently oriented 2-manifold ([`Mesh::check_closed_manifold`]). Vertices are
/// numbered after welding by position ([`Mesh::weld_by_position`]): each is the first vertex at its position.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ManifoldError {
    /// A triangle refers to a vertex the mesh does not have.
    #[error("triangle {triangle}: index {index} out of range (vertex count {vertices})")]
    IndexOutOfRange {
        /// The triangle's index.
        triangle: usize,
        /// The index it holds.
        index: u32,
        /// How many vertices the mesh has.
        vertices: usize,
    },
    /// Two corners of a triangle are the same vertex once welded: the triangle has an edge of zero length.
    #[error("triangle {triangle} has a collapsed edge after welding")]
    CollapsedEdge {
        /// The triangle's index.
        triangle: usize,
    },
    /// A directed edge is used by more than one triangle: neighbours wind inconsistently, or more than two
    /// triangles meet at the edge.
    #[error(
        "directed edge {from}->{to} is used {count} times (inconsistent winding or non-manifold)"
    )]
    RepeatedEdge {
        /// The edge's first vertex (welded).
        from: u32,
        /// The edge's second vertex (welded).
        to: u32,
        /// How many triangles use it in this direction.
        count: u32,
    },
    /// An edge without a triangle on its other side: the surface has a hole (or a boundary) there.
    #[error("edge {from}-{to} has only one triangle: the surface has a hole")]
    Hole {
        /// The edge's first vertex (welded), as its one triangle runs along it.
        from: u32,
        /// The edge's second vertex (welded).
        to: u32,
    },
}

/// An indexed triangle mesh with per-vertex normals and optional texture coordinates.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Mesh {
    /// Vertex positions.
    pub positions: Vec<[f32; 3]>,
    /// Unit vertex normals, one per position.
    pub normals: Vec<[f32; 3]>,
    /// `TEXCOORD_0` as `(u, v)` with glTF's top-left origin, one per position; empty when UVs are off.
    pub uvs: Vec<[f32; 2]>,
    /// Triangle list, three indices per triangle, counter-clockwise seen from outside.
    pub indices: Vec<u32>,
    /// True when the mesh bounds a solid (a closed 2-manifold once duplicated vertices are welded by
    /// position), so a renderer may cull back faces; false for open surfaces, which are drawn two-sided.
    pub closed: bool,
}

impl Mesh {
    /// Number of vertices.
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }

    /// Whether the mesh carries texture coordinates.
    pub fn has_uvs(&self) -> bool {
        !self.uvs.is_empty()
    }

    /// The triangle `t` as three vertex indices.
    pub fn triangle(&self, t: usize) -> [u32; 3] {
        [
            self.indices[3 * t],
            self.indices[3 * t + 1],
            self.indices[3 * t + 2],
        ]
    }

    /// Axis-aligned bounds `(min, max)` of the positions, or `None` for an empty mesh.
    pub fn bounds(&self) -> Option<([f32; 3], [f32; 3])> {
        let first = *self.positions.first()?;
        let mut lo = first;
        let mut hi = first;
        for p in &self.positions {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        Some((lo, hi))
    }

    /// Unnormalised geometric normal of triangle `t` (twice its area in length), computed in f64 from the
    /// stored f32 positions so that "zero area" means zero in the file.
    pub fn face_cross(&self, t: usize) -> [f64; 3] {
        let [a, b, c] = self
            .triangle(t)
            .map(|i| self.positions[i as usize].map(f64::from));
        let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
        [
            u[1] * v[2] - u[2] * v[1],
            u[2] * v[0] - u[0] * v[2],
            u[0] * v[1] - u[1] * v[0],
        ]
    }

    /// Runs every structural check of SPEC §4 and returns what failed, empty when the mesh is sound.
    ///
    /// `normal_tolerance` bounds `| |n| − 1 |` (SPEC: 1e-6). Closedness is only checked when
    /// [`Mesh::closed`] is set.
    pub fn problems(&self, normal_tolerance: f64) -> Vec<String> {
        let mut out = Vec::new();
        let n = self.positions.len();
        if self.normals.len() != n {
            out.push(format!(
                "{} normals for {} positions",
                self.normals.len(),
                n
            ));
            return out;
        }
        if !self.uvs.is_empty() && self.uvs.len() != n {
            out.push(format!("{} uvs for {} positions", self.uvs.len(), n));
        }
        if !self.indices.len().is_multiple_of(3) {
            out.push(format!(
                "index count {} is not a multiple of 3",
                self.indices.len()
            ));
            return out;
        }
        if let Some(&i) = self.indices.iter().find(|&&i| i as usize >= n) {
            out.push(format!("index {i} out of range (vertex count {n})"));
            return out;
        }
        for (i, p) in self.positions.iter().enumerate() {
            if p.iter().any(|c| !c.is_finite()) {
                out.push(format!("vertex {i}: position {p:?} is not finite"));
                break;
            }
        }
        for (i, m) in self.normals.iter().enumerate() {
            let len = m.iter().map(|&c| f64::from(c).powi(2)).sum::<f64>().sqrt();
            if !len.is_finite() || (len - 1.0).abs() > normal_tolerance {
                out.push(format!("vertex {i}: normal {m:?} has length {len}"));
                break;
            }
        }
        for (i, uv) in self.uvs.iter().enumerate() {
            if uv.iter().any(|c| !c.is_finite()) {
                out.push(format!("vertex {i}: uv {uv:?} is not finite"));
                break;
            }
        }
        for t in 0..self.triangle_count() {
            let f = self.face_cross(t);
            if f == [0.0; 3] {
                out.push(format!("triangle {t} {:?} has zero area", self.triangle(t)));
                break;
            }
            let bad = self.triangle(t).into_iter().find(|&i| {
                let m = self.normals[i as usize].map(f64::from);
                f[0] * m[0] + f[1] * m[1] + f[2] * m[2] <= 0.0
            });
            if let Some(i) = bad {
                out.push(format!(
                    "triangle {t} {:?}: vertex {i} normal {:?} is not on the outer side of the face",
                    self.triangle(t),
                    self.normals[i as usize]
                ));
                break;
            }
        }
        if self.closed {
            if let Err(e) = self.check_closed_manifold() {
                out.push(e.to_string());
            } else if self.signed_volume() <= 0.0 {
                out.push(format!(
                    "closed mesh has signed volume {} <= 0: it winds inside out",
                    self.signed_volume()
                ));
            }
        }
        out
    }

    /// Checks that the mesh is a closed, consistently oriented 2-manifold once vertices with bitwise-equal
    /// positions are welded: every directed edge appears exactly once and its reverse exactly once. The error
    /// names the first problem found (vertices by their welded index); an index past the last vertex is one,
    /// not a panic.
    pub fn check_closed_manifold(&self) -> Result<(), ManifoldError> {
        let weld = self.weld_by_position();
        let mut edges: HashMap<(u32, u32), u32> = HashMap::with_capacity(self.indices.len());
        for t in 0..self.triangle_count() {
            let corners = self.triangle(t);
            if let Some(&index) = corners.iter().find(|&&i| i as usize >= weld.len()) {
                return Err(ManifoldError::IndexOutOfRange {
                    triangle: t,
                    index,
                    vertices: weld.len(),
                });
            }
            let [a, b, c] = corners.map(|i| weld[i as usize]);
            for (p, q) in [(a, b), (b, c), (c, a)] {
                if p == q {
                    return Err(ManifoldError::CollapsedEdge { triangle: t });
                }
                *edges.entry((p, q)).or_default() += 1;
            }
        }
        for (&(from, to), &count) in &edges {
            if count != 1 {
                return Err(ManifoldError::RepeatedEdge { from, to, count });
            }
            if !edges.contains_key(&(to, from)) {
                return Err(ManifoldError::Hole { from, to });
            }
        }
        Ok(())
    }

    /// Maps each vertex to the first vertex with the bitwise-same position (`-0.0` counts as `0.0`).
    pub fn weld_by_position(&self) -> Vec<u32> {
        let mut first: HashMap<[u32; 3], u32> = HashMap::with_capacity(self.positions.len());
        self.positions
            .iter()
            .enumerate()
            .map(|(i, p)| {
                *first
                    .entry(p.map(|c| (c + 0.0).to_bits()))
                    .or_insert(i as u32)
            })
            .collect()
    }

    /// A tight sphere around the mesh for framing, `None` when it has no vertices: centred on its bounding box's
    /// middle, the radius reaching the farthest vertex. It always contains the mesh, and is smaller than the
    /// box's own sphere by up to √3 (for a sphere mesh, whose box corners lie far outside it), so objects fill
    /// more of the image.
    pub fn enclosing_sphere(&self) -> Option<(Vec3, f32)> {
        let (lo, hi) = self.bounds()?;
        let center = Vec3::from(lo) * 0.5 + Vec3::from(hi) * 0.5;
        let radius = self
            .positions
            .iter()
            .map(|&p| Vec3::from(p).distance(center))
            .fold(0.0, f32::max);
        Some((center, radius))
    }

    /// Signed volume enclosed by the triangles (divergence theorem, in f64): positive when a closed mesh
    /// winds counter-clockwise seen from outside.
    pub fn signed_volume(&self) -> f64 {
        let mut v = 0.0;
        for t in 0..self.triangle_count() {
            let [a, b, c] = self
                .triangle(t)
                .map(|i| self.positions[i as usize].map(f64::from));
            v += a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
                + a[2] * (b[0] * c[1] - b[1] * c[0]);
        }
        v / 6.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A mesh of `triangles` over `positions` (normals and closedness do not matter to the check).
    fn mesh(positions: &[[f32; 3]], triangles: &[[u32; 3]]) -> Mesh {
        Mesh {
            positions: positions.to_vec(),
            normals: vec![[0.0, 0.0, 1.0]; positions.len()],
            indices: triangles.iter().flatten().copied().collect(),
            closed: true,
            ..Mesh::default()
        }
    }

    const TETRA: [[f32; 3]; 4] = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
    ];

    #[test]
    fn closed_manifold_problems_name_the_triangle_or_edge() {
        // A tetrahedron, wound outward: sound.
        let faces = [[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]];
        assert_eq!(mesh(&TETRA, &faces).check_closed_manifold(), Ok(()));

        // A fifth vertex at vertex 1's position welds to it, so triangle 1 [0, 4, 1] collapses.
        let mut at = TETRA.to_vec();
        at.push(TETRA[1]);
        let e = mesh(&at, &[[0, 2, 1], [0, 4, 1]])
            .check_closed_manifold()
            .unwrap_err();
        assert_eq!(e, ManifoldError::CollapsedEdge { triangle: 1 });
        assert_eq!(
            e.to_string(),
            "triangle 1 has a collapsed edge after welding"
        );

        // The same triangle twice: each of its directed edges is used twice.
        let e = mesh(&TETRA, &[[0, 1, 2], [0, 1, 2]])
            .check_closed_manifold()
            .unwrap_err();
        let ManifoldError::RepeatedEdge { from, to, count } = e else {
            panic!("{e:?}")
        };
        assert_eq!(count, 2);
        assert!([(0, 1), (1, 2), (2, 0)].contains(&(from, to)), "{e}");
        assert_eq!(
            e.to_string(),
            format!(
                "directed edge {from}->{to} is used 2 times (inconsistent winding or non-manifold)"
            )
        );

        // An index past the last vertex is refused, not followed.
        let e = mesh(&TETRA, &[[0, 2, 1], [0, 1, 7]])
            .check_closed_manifold()
            .unwrap_err();
        assert_eq!(
            e,
            ManifoldError::IndexOutOfRange {
                triangle: 1,
                index: 7,
                vertices: 4
            }
        );
        assert_eq!(
            e.to_string(),
            "triangle 1: index 7 out of range (vertex count 4)"
        );

        // One face missing: its three edges have only one triangle each.
        let e = mesh(&TETRA, &faces[..3])
            .check_closed_manifold()
            .unwrap_err();
        let ManifoldError::Hole { from, to } = e else {
            panic!("{e:?}")
        };
        assert!([(0, 2), (3, 0), (2, 3)].contains(&(from, to)), "{e}");
        assert_eq!(
            e.to_string(),
            format!("edge {from}-{to} has only one triangle: the surface has a hole")
        );
        // `problems` reports the same message.
        assert!(
            mesh(&TETRA, &faces[..3])
                .problems(1.0)
                .iter()
                .any(|p| p.ends_with("has only one triangle: the surface has a hole")),
        );
    }
}
