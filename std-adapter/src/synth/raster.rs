//! The rasteriser: draws a [`Model`] seen by the [virtual camera](super::camera) into a
//! z-buffer, so only the surface nearest to the camera at each pixel is kept (hidden
//! surfaces removed, issue 3). Each pixel remembers which triangle it shows and the
//! perspective-correct barycentric weights there, so colours are looked up once per visible
//! pixel afterwards ([`ZBuffer::shade`]).

use nalgebra::{Isometry3, Point3};

use super::camera::Intrinsics;
use super::mesh::Model;

/// Triangles with a vertex closer to the camera centre than this (metres) are not drawn:
/// the sensor sees nothing there anyway (its range starts at 0.4 m).
const NEAR_CLIP: f32 = 0.01;

/// The surface seen at one pixel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    /// Index of the [`Mesh`](super::mesh::Mesh) in the model's parts.
    pub part: u32,
    /// Index of the triangle in that part.
    pub triangle: u32,
    /// Perspective-correct barycentric weights of the triangle's corners.
    pub weights: [f32; 3],
}

/// A depth image with, per pixel, the nearest surface drawn so far.
#[derive(Debug, Clone)]
pub struct ZBuffer {
    intrinsics: Intrinsics,
    depth: Vec<f32>,
    hits: Vec<Option<Hit>>,
    camera_vertices: Vec<([f32; 2], f32)>,
    drawn: Option<Rect>,
}

/// An inclusive pixel rectangle: columns `u0..=u1`, rows `v0..=v1`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Rect {
    /// First column.
    pub u0: usize,
    /// First row.
    pub v0: usize,
    /// Last column.
    pub u1: usize,
    /// Last row.
    pub v1: usize,
}

impl Rect {
    /// The row-major index ranges of the rectangle's rows in an image `width` wide.
    pub fn rows(self, width: usize) -> impl Iterator<Item = std::ops::Range<usize>> {
        (self.v0..=self.v1).map(move |v| v * width + self.u0..v * width + self.u1 + 1)
    }

    fn union(self, other: Rect) -> Rect {
        Rect {
            u0: self.u0.min(other.u0),
            v0: self.v0.min(other.v0),
            u1: self.u1.max(other.u1),
            v1: self.v1.max(other.v1),
        }
    }
}

impl ZBuffer {
    /// An empty buffer (depth +∞ everywhere) for images of `intrinsics`.
    pub fn new(intrinsics: Intrinsics) -> Self {
        let n = intrinsics.pixel_count();
        ZBuffer {
            intrinsics,
            depth: vec![f32::INFINITY; n],
            hits: vec![None; n],
            camera_vertices: Vec::new(),
            drawn: None,
        }
    }

    /// The camera the buffer renders for.
    pub fn intrinsics(&self) -> &Intrinsics {
        &self.intrinsics
    }

    /// Clears every pixel back to empty (only the [drawn](ZBuffer::drawn) part needs it).
    pub fn clear(&mut self) {
        if let Some(rect) = self.drawn.take() {
            for row in rect.rows(self.intrinsics.width as usize) {
                self.depth
                    .get_mut(row.clone())
                    .into_iter()
                    .flatten()
                    .for_each(|d| *d = f32::INFINITY);
                self.hits
                    .get_mut(row)
                    .into_iter()
                    .flatten()
                    .for_each(|h| *h = None);
            }
        }
    }

    /// The smallest rectangle holding every pixel drawn since the last clear (`None`: none).
    pub fn drawn(&self) -> Option<Rect> {
        self.drawn
    }

    /// Depth per pixel (row-major, metres along the optical axis; +∞ where nothing drawn).
    pub fn depth(&self) -> &[f32] {
        &self.depth
    }

    /// The surface hit at each pixel (row-major).
    pub fn hits(&self) -> &[Option<Hit>] {
        &self.hits
    }

    /// Draws every triangle of `model` placed in the camera frame by `pose` (object →
    /// camera), keeping at each pixel centre the nearest surface.
    pub fn draw(&mut self, model: &Model, pose: &Isometry3<f32>) {
        for (part_index, part) in model.parts.iter().enumerate() {
            let k = self.intrinsics;
            self.camera_vertices.clear();
            self.camera_vertices.extend(part.positions.iter().map(|p| {
                let c = pose.transform_point(&Point3::new(p[0], p[1], p[2]));
                let uv = k.project([c.x, c.y, c.z]).unwrap_or([0.0; 2]);
                (uv, c.z)
            }));
            for (tri_index, tri) in part.triangles.iter().enumerate() {
                let corners = tri.map(|v| self.camera_vertices.get(v as usize).copied());
                if let [Some(a), Some(b), Some(c)] = corners {
                    self.draw_triangle([a, b, c], part_index as u32, tri_index as u32);
                }
            }
        }
    }

    /// Rasterises one triangle given its corners' pixel coordinates and depths.
    fn draw_triangle(&mut self, corners: [([f32; 2], f32); 3], part: u32, triangle: u32) {
        if corners.iter().any(|&(_, z)| z < NEAR_CLIP) {
            return;
        }
        let [(p0, z0), (p1, z1), (p2, z2)] = corners;
        let area = edge(p0, p1, p2);
        if area.abs() < 1e-12 || !area.is_finite() {
            return;
        }
        let (w, h) = (self.intrinsics.width as f32, self.intrinsics.height as f32);
        let lo_u = p0[0].min(p1[0]).min(p2[0]).ceil().max(0.0);
        let hi_u = p0[0].max(p1[0]).max(p2[0]).floor().min(w - 1.0);
        let lo_v = p0[1].min(p1[1]).min(p2[1]).ceil().max(0.0);
        let hi_v = p0[1].max(p1[1]).max(p2[1]).floor().min(h - 1.0);
        if lo_u > hi_u || lo_v > hi_v {
            return;
        }
        let rect = Rect {
            u0: lo_u as usize,
            v0: lo_v as usize,
            u1: hi_u as usize,
            v1: hi_v as usize,
        };
        self.drawn = Some(self.drawn.map_or(rect, |d| d.union(rect)));
        let inv_z = [1.0 / z0, 1.0 / z1, 1.0 / z2];
        let width = self.intrinsics.width as usize;
        for v in lo_v as usize..=hi_v as usize {
            for u in lo_u as usize..=hi_u as usize {
                let p = [u as f32, v as f32];
                let l = [
                    edge(p1, p2, p) / area,
                    edge(p2, p0, p) / area,
                    edge(p0, p1, p) / area,
                ];
                if l.iter().any(|&li| li < 0.0) {
                    continue;
                }
                let iz = l[0] * inv_z[0] + l[1] * inv_z[1] + l[2] * inv_z[2];
                let z = 1.0 / iz;
                let index = v * width + u;
                if let (Some(d), Some(hit)) = (self.depth.get_mut(index), self.hits.get_mut(index))
                    && z < *d
                {
                    *d = z;
                    let weights = [
                        l[0] * inv_z[0] * z,
                        l[1] * inv_z[1] * z,
                        l[2] * inv_z[2] * z,
                    ];
                    *hit = Some(Hit {
                        part,
                        triangle,
                        weights,
                    });
                }
            }
        }
    }

    /// The colour of the surface at each pixel (row-major; `None` where nothing was drawn).
    pub fn shade(&self, model: &Model) -> Vec<Option<[u8; 3]>> {
        self.hits
            .iter()
            .map(|hit| {
                let hit = (*hit)?;
                let part = model.parts.get(hit.part as usize)?;
                Some(part.colour_at(hit.triangle as usize, hit.weights))
            })
            .collect()
    }
}

/// Twice the signed area of the triangle `(a, b, c)` (positive when counter-clockwise in
/// image coordinates).
fn edge(a: [f32; 2], b: [f32; 2], c: [f32; 2]) -> f32 {
    (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
}

#[cfg(test)]
mod tests {
    use super::super::mesh::{Colouring, Mesh};
    use super::*;

    /// A square of side `s` at depth `z` facing the camera, centred on the optical axis.
    fn square(z: f32, s: f32, rgb: [u8; 3]) -> Mesh {
        let h = s / 2.0;
        Mesh {
            positions: vec![[-h, -h, z], [h, -h, z], [h, h, z], [-h, h, z]],
            triangles: vec![[0, 1, 2], [0, 2, 3]],
            colouring: Colouring::Uniform(rgb),
        }
    }

    /// Pixel (320, 240), half a pixel right of and below the optical axis.
    const CENTRE: usize = 240 * 640 + 320;

    #[test]
    fn nearer_surface_hides_the_one_behind_in_any_drawing_order() {
        let near = square(1.0, 0.2, [255, 0, 0]);
        let far = square(1.5, 1.2, [0, 0, 255]);
        for parts in [vec![near.clone(), far.clone()], vec![far, near]] {
            let model = Model { parts };
            let mut buf = ZBuffer::new(Intrinsics::KINECT);
            buf.draw(&model, &Isometry3::identity());
            let colours = buf.shade(&model);
            let c = CENTRE;
            assert!((buf.depth()[c] - 1.0).abs() < 1e-5);
            assert_eq!(colours[c], Some([255, 0, 0]));
            // 0.2 m at 1 m covers 105 px; 150 px right of centre only the far square shows.
            assert_eq!(colours[c + 150], Some([0, 0, 255]));
            assert!((buf.depth()[c + 150] - 1.5).abs() < 1e-5);
            assert_eq!(colours[c + 300], None);
        }
    }

    #[test]
    fn covered_area_matches_the_projection() {
        let model = Model {
            parts: vec![square(1.0, 0.2, [1, 1, 1])],
        };
        let mut buf = ZBuffer::new(Intrinsics::KINECT);
        buf.draw(&model, &Isometry3::identity());
        let covered = buf.hits().iter().filter(|h| h.is_some()).count();
        // 0.2 m at 1 m spans 105 px; the square covers about 105² pixel centres.
        assert!((105 * 105..=107 * 107).contains(&covered), "{covered}");
    }

    #[test]
    fn tilted_plane_depth_is_perspective_correct() {
        // A plane z = 1 + x through a wide triangle: every drawn pixel must lie on it.
        let mesh = Mesh {
            positions: vec![[-0.3, -0.3, 0.7], [0.3, -0.3, 1.3], [0.0, 0.3, 1.0]],
            triangles: vec![[0, 1, 2]],
            colouring: Colouring::Uniform([0; 3]),
        };
        let model = Model { parts: vec![mesh] };
        let mut buf = ZBuffer::new(Intrinsics::KINECT);
        buf.draw(&model, &Isometry3::identity());
        let k = Intrinsics::KINECT;
        let mut checked = 0;
        for (i, &z) in buf.depth().iter().enumerate() {
            if z.is_finite() {
                let p = k.back_project((i % 640) as f32, (i / 640) as f32, z);
                assert!((p[2] - (1.0 + p[0])).abs() < 1e-4, "{p:?}");
                checked += 1;
            }
        }
        assert!(checked > 1000);
    }

    #[test]
    fn triangles_behind_the_camera_are_skipped_and_clear_empties() {
        let model = Model {
            parts: vec![square(-1.0, 0.2, [1, 1, 1])],
        };
        let mut buf = ZBuffer::new(Intrinsics::KINECT);
        buf.draw(&model, &Isometry3::identity());
        assert!(buf.hits().iter().all(Option::is_none));
        let front = Model {
            parts: vec![square(1.0, 0.2, [1, 1, 1])],
        };
        buf.draw(&front, &Isometry3::identity());
        assert!(buf.hits().iter().any(Option::is_some));
        let rect = buf.drawn().unwrap();
        // 0.2 m at 1 m: 105 px around the principal point (319.5, 239.5).
        assert_eq!((rect.u0, rect.u1, rect.v0, rect.v1), (267, 372, 187, 292));
        let inside: usize = rect.rows(640).map(|r| r.len()).sum();
        assert_eq!(inside, 106 * 106);
        buf.clear();
        assert_eq!(buf.drawn(), None);
        assert!(buf.hits().iter().all(Option::is_none));
        assert!(buf.depth().iter().all(|d| d.is_infinite()));
    }
}
