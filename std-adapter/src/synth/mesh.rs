//! Triangle meshes to render: positions in metres in the object's own frame, triangles as
//! vertex-index triples, and where each surface point's colour comes from (a per-mesh
//! colour, per-vertex colours, or a UV-mapped texture — issue 3).

use std::sync::Arc;

use image::RgbImage;

/// The colour of a mesh with no material, texture or vertex colour.
pub const DEFAULT_GREY: [u8; 3] = [160, 160, 160];

/// Where the colour of a mesh's surface comes from.
#[derive(Debug, Clone)]
pub enum Colouring {
    /// One colour for the whole mesh (e.g. an MTL `Kd` without a texture).
    Uniform([u8; 3]),
    /// One colour per vertex (same length as the positions), interpolated over triangles.
    PerVertex(Vec<[u8; 3]>),
    /// Texture coordinates per vertex (OBJ convention: `v` = 0 at the bottom row, wrapping
    /// outside [0, 1]), sampled at the nearest texel.
    Textured {
        /// One `(u, v)` per vertex.
        uvs: Vec<[f32; 2]>,
        /// The texture image.
        texture: Arc<RgbImage>,
    },
}

/// A triangle mesh with one [`Colouring`].
#[derive(Debug, Clone)]
pub struct Mesh {
    /// Vertex positions, metres, object frame.
    pub positions: Vec<[f32; 3]>,
    /// Triangles as indices into `positions`.
    pub triangles: Vec<[u32; 3]>,
    /// Surface colour.
    pub colouring: Colouring,
}

/// What is inconsistent in a [`Mesh`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MeshError {
    /// A triangle refers to a vertex that does not exist.
    #[error("triangle {triangle} refers to vertex {vertex}, but the mesh has {vertices} vertices")]
    IndexOutOfRange {
        /// The triangle's index.
        triangle: usize,
        /// The missing vertex.
        vertex: u32,
        /// How many vertices there are.
        vertices: usize,
    },
    /// Per-vertex colours or texture coordinates do not match the vertex count.
    #[error("{what} has {found} entries for {vertices} vertices")]
    AttributeLength {
        /// `"vertex colours"` or `"texture coordinates"`.
        what: &'static str,
        /// Entries present.
        found: usize,
        /// Vertices.
        vertices: usize,
    },
    /// A vertex has a NaN or infinite coordinate.
    #[error("vertex {0} has a non-finite coordinate")]
    NonFinite(usize),
    /// The texture image has no pixels.
    #[error("the texture image is empty")]
    EmptyTexture,
    /// The model has no triangle at all.
    #[error("the model has no triangles")]
    NoTriangles,
}

impl Mesh {
    /// Checks that every index, attribute and coordinate is usable, so rendering can index
    /// without failing.
    pub fn validate(&self) -> Result<(), MeshError> {
        let vertices = self.positions.len();
        if let Some(i) = self
            .positions
            .iter()
            .position(|p| p.iter().any(|c| !c.is_finite()))
        {
            return Err(MeshError::NonFinite(i));
        }
        for (triangle, tri) in self.triangles.iter().enumerate() {
            if let Some(&vertex) = tri.iter().find(|&&v| v as usize >= vertices) {
                return Err(MeshError::IndexOutOfRange {
                    triangle,
                    vertex,
                    vertices,
                });
            }
        }
        let attribute = match &self.colouring {
            Colouring::Uniform(_) => None,
            Colouring::PerVertex(c) => Some(("vertex colours", c.len())),
            Colouring::Textured { uvs, texture } => {
                if texture.width() == 0 || texture.height() == 0 {
                    return Err(MeshError::EmptyTexture);
                }
                Some(("texture coordinates", uvs.len()))
            }
        };
        match attribute {
            Some((what, found)) if found != vertices => Err(MeshError::AttributeLength {
                what,
                found,
                vertices,
            }),
            _ => Ok(()),
        }
    }

    /// The colour at barycentric weights `w` (summing to 1) of triangle `tri`; black for a
    /// triangle index out of range (never the case for a [validated](Mesh::validate) mesh).
    pub fn colour_at(&self, tri: usize, w: [f32; 3]) -> [u8; 3] {
        let Some(&[a, b, c]) = self.triangles.get(tri) else {
            return [0; 3];
        };
        let corners = [a as usize, b as usize, c as usize];
        match &self.colouring {
            Colouring::Uniform(rgb) => *rgb,
            Colouring::PerVertex(colours) => {
                let mut out = [0.0f32; 3];
                for (&v, &wi) in corners.iter().zip(&w) {
                    let rgb = colours.get(v).copied().unwrap_or_default();
                    for (o, &ch) in out.iter_mut().zip(&rgb) {
                        *o += wi * f32::from(ch);
                    }
                }
                out.map(|ch| ch.round().clamp(0.0, 255.0) as u8)
            }
            Colouring::Textured { uvs, texture } => {
                let mut uv = [0.0f32; 2];
                for (&v, &wi) in corners.iter().zip(&w) {
                    let t = uvs.get(v).copied().unwrap_or_default();
                    uv[0] += wi * t[0];
                    uv[1] += wi * t[1];
                }
                sample_nearest(texture, uv)
            }
        }
    }
}

/// The texel nearest to `uv` (OBJ convention, wrapping), black for an empty image.
pub fn sample_nearest(texture: &RgbImage, uv: [f32; 2]) -> [u8; 3] {
    let (w, h) = texture.dimensions();
    let wrap = |t: f32| t - t.floor();
    let col = ((wrap(uv[0]) * w as f32) as u32).min(w.saturating_sub(1));
    let row = (((1.0 - wrap(uv[1])) * h as f32) as u32).min(h.saturating_sub(1));
    texture.get_pixel_checked(col, row).map_or([0; 3], |p| p.0)
}

/// An object to render: one or more [`Mesh`]es (parts with their own colouring) sharing the
/// object's frame.
#[derive(Debug, Clone)]
pub struct Model {
    /// The parts.
    pub parts: Vec<Mesh>,
}

impl Model {
    /// Validates every part and that there is at least one triangle.
    pub fn validate(&self) -> Result<(), MeshError> {
        for part in &self.parts {
            part.validate()?;
        }
        if self.parts.iter().all(|p| p.triangles.is_empty()) {
            return Err(MeshError::NoTriangles);
        }
        Ok(())
    }

    /// The axis-aligned bounds `(min, max)` of all vertices used by a triangle.
    pub fn bounds(&self) -> ([f32; 3], [f32; 3]) {
        let mut lo = [f32::INFINITY; 3];
        let mut hi = [f32::NEG_INFINITY; 3];
        for part in &self.parts {
            for tri in &part.triangles {
                for &v in tri {
                    if let Some(p) = part.positions.get(v as usize) {
                        for k in 0..3 {
                            lo[k] = lo[k].min(p[k]);
                            hi[k] = hi[k].max(p[k]);
                        }
                    }
                }
            }
        }
        (lo, hi)
    }

    /// Total triangle count.
    pub fn triangle_count(&self) -> usize {
        self.parts.iter().map(|p| p.triangles.len()).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn triangle(colouring: Colouring) -> Mesh {
        Mesh {
            positions: vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            triangles: vec![[0, 1, 2]],
            colouring,
        }
    }

    #[test]
    fn validation_names_the_fault() {
        assert_eq!(triangle(Colouring::Uniform([1, 2, 3])).validate(), Ok(()));
        let mut bad = triangle(Colouring::Uniform([0; 3]));
        bad.triangles.push([0, 1, 7]);
        assert_eq!(
            bad.validate(),
            Err(MeshError::IndexOutOfRange {
                triangle: 1,
                vertex: 7,
                vertices: 3
            })
        );
        let short = triangle(Colouring::PerVertex(vec![[0; 3]]));
        assert!(matches!(
            short.validate(),
            Err(MeshError::AttributeLength { found: 1, .. })
        ));
        let mut nan = triangle(Colouring::Uniform([0; 3]));
        nan.positions[2][1] = f32::NAN;
        assert_eq!(nan.validate(), Err(MeshError::NonFinite(2)));
        assert_eq!(
            Model { parts: vec![] }.validate(),
            Err(MeshError::NoTriangles)
        );
    }

    #[test]
    fn vertex_colours_interpolate() {
        let m = triangle(Colouring::PerVertex(vec![
            [255, 0, 0],
            [0, 255, 0],
            [0, 0, 255],
        ]));
        assert_eq!(m.colour_at(0, [1.0, 0.0, 0.0]), [255, 0, 0]);
        assert_eq!(m.colour_at(0, [0.5, 0.5, 0.0]), [128, 128, 0]);
        assert_eq!(m.colour_at(5, [1.0, 0.0, 0.0]), [0, 0, 0]);
    }

    #[test]
    fn texture_v_runs_bottom_up_and_wraps() {
        let mut tex = RgbImage::new(2, 2);
        tex.put_pixel(0, 0, image::Rgb([10, 0, 0])); // top-left
        tex.put_pixel(1, 1, image::Rgb([0, 20, 0])); // bottom-right
        tex.put_pixel(0, 1, image::Rgb([0, 0, 30])); // bottom-left
        assert_eq!(sample_nearest(&tex, [0.25, 0.75]), [10, 0, 0]);
        assert_eq!(sample_nearest(&tex, [0.75, 0.25]), [0, 20, 0]);
        assert_eq!(sample_nearest(&tex, [1.25, -0.25]), [10, 0, 0]);
        assert_eq!(sample_nearest(&tex, [1.0, 0.0]), [0, 0, 30]);
    }
}
