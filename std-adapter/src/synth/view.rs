//! One RGB-D view: render a model at a pose, add sensor noise, drop what the sensor cannot
//! measure, and back-project the remaining pixels into a coloured point cloud in the
//! object's frame (issue 3), with the camera position as the cloud's viewpoint.

use lense_core::Point;
use nalgebra::Point3;
use rand::Rng;

use super::camera::Intrinsics;
use super::mesh::Model;
use super::noise::add_kinect_noise;
use super::raster::ZBuffer;
use crate::io::PointCloud;

/// Renders views with one reusable z-buffer; after [`Renderer::render`] the last view's
/// depth and colour images can be read back (for previews).
#[derive(Debug, Clone)]
pub struct Renderer {
    buffer: ZBuffer,
    depth: Vec<f32>,
}

impl Renderer {
    /// A renderer for `camera`'s images.
    pub fn new(camera: Intrinsics) -> Self {
        Renderer {
            buffer: ZBuffer::new(camera),
            depth: vec![f32::INFINITY; camera.pixel_count()],
        }
    }

    /// Renders `model` placed by `pose` (object → camera), with Kinect depth noise drawn from
    /// `noise` if given, and returns the measured points in the object's frame.
    pub fn render<R: Rng + ?Sized>(
        &mut self,
        model: &Model,
        pose: &nalgebra::Isometry3<f32>,
        mut noise: Option<&mut R>,
    ) -> PointCloud {
        let camera = *self.buffer.intrinsics();
        let width = camera.width as usize;
        // Only the part of the image drawn last time and this time can hold a depth.
        if let Some(last) = self.buffer.drawn() {
            for row in last.rows(width) {
                self.depth
                    .get_mut(row)
                    .into_iter()
                    .flatten()
                    .for_each(|z| *z = f32::INFINITY);
            }
        }
        self.buffer.clear();
        self.buffer.draw(model, pose);
        let eye = pose.inverse_transform_point(&Point3::origin());
        let mut cloud = PointCloud {
            viewpoint: [eye.x, eye.y, eye.z],
            ..PointCloud::default()
        };
        let Some(rect) = self.buffer.drawn() else {
            return cloud;
        };
        for row in rect.rows(width) {
            let (Some(depth), Some(drawn), Some(hits)) = (
                self.depth.get_mut(row.clone()),
                self.buffer.depth().get(row.clone()),
                self.buffer.hits().get(row.clone()),
            ) else {
                continue;
            };
            depth.copy_from_slice(drawn);
            if let Some(rng) = noise.as_deref_mut() {
                add_kinect_noise(depth, rng);
            }
            for ((i, z), hit) in row.zip(depth.iter_mut()).zip(hits) {
                let Some(hit) = hit.filter(|_| camera.measures(*z)) else {
                    *z = f32::INFINITY;
                    continue;
                };
                let Some(part) = model.parts.get(hit.part as usize) else {
                    continue;
                };
                let [r, g, b] = part.colour_at(hit.triangle as usize, hit.weights);
                let [x, y, cz] = camera.back_project((i % width) as f32, (i / width) as f32, *z);
                let p = pose.inverse_transform_point(&Point3::new(x, y, cz));
                cloud.points.push(Point::xyz_rgb(p.x, p.y, p.z, r, g, b));
            }
        }
        cloud
    }

    /// The camera the renderer draws for.
    pub fn intrinsics(&self) -> &Intrinsics {
        self.buffer.intrinsics()
    }

    /// The last view's measured depth per pixel (row-major, metres; +∞ where the sensor
    /// reported nothing).
    pub fn depth(&self) -> &[f32] {
        &self.depth
    }

    /// The last view's colour per pixel where a depth was measured.
    pub fn colours(&self, model: &Model) -> Vec<Option<[u8; 3]>> {
        let shaded = self.buffer.shade(model);
        shaded
            .into_iter()
            .zip(&self.depth)
            .map(|(c, z)| c.filter(|_| z.is_finite()))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
    use rand::rngs::Xoshiro256PlusPlus;

    use super::super::shapes::cuboid;
    use super::*;

    fn cube_model() -> Model {
        Model {
            parts: vec![cuboid([0.0; 3], [0.1; 3], [200, 10, 10])],
        }
    }

    #[test]
    fn points_come_back_in_the_object_frame_on_the_visible_face() {
        // Turned 90° about y (object +x → camera −z) and pushed 1 m away: the camera sees the
        // cube's +x face.
        let pose = Isometry3::from_parts(
            Translation3::new(0.0, 0.0, 1.0),
            UnitQuaternion::from_axis_angle(&Vector3::y_axis(), std::f32::consts::FRAC_PI_2),
        );
        let mut r = Renderer::new(Intrinsics::KINECT);
        let cloud = r.render::<Xoshiro256PlusPlus>(&cube_model(), &pose, None);
        // A 0.1 m face at 0.95 m covers about 55² pixels.
        assert!(
            (2800..=3300).contains(&cloud.points.len()),
            "{}",
            cloud.points.len()
        );
        for p in &cloud.points {
            assert!((p.x - 0.05).abs() < 1e-4, "{p:?}");
            assert!(p.y.abs() <= 0.0501 && p.z.abs() <= 0.0501);
            assert_eq!([p.r, p.g, p.b], [200, 10, 10]);
        }
        // The camera sits 1 m out along the object's +x axis.
        let v = cloud.viewpoint;
        assert!(
            (v[0] - 1.0).abs() < 1e-5 && v[1].abs() < 1e-5 && v[2].abs() < 1e-5,
            "{v:?}"
        );
        let measured = r.depth().iter().filter(|z| z.is_finite()).count();
        assert_eq!(measured, cloud.points.len());
        assert_eq!(r.colours(&cube_model()).iter().flatten().count(), measured);
    }

    #[test]
    fn kinect_noise_moves_points_along_the_ray_by_the_model_sigma() {
        // The cube's −z face 0.95 m straight ahead: rays are within 3° of the z axis, so the
        // noise shows as the spread of the points' z about the face.
        let pose = Isometry3::translation(0.0, 0.0, 1.0);
        let mut r = Renderer::new(Intrinsics::KINECT);
        let exact = r.render::<Xoshiro256PlusPlus>(&cube_model(), &pose, None);
        assert!(exact.points.iter().all(|p| (p.z + 0.05).abs() < 1e-5));
        let mut rng = <Xoshiro256PlusPlus as rand::SeedableRng>::seed_from_u64(9);
        let noisy = r.render(&cube_model(), &pose, Some(&mut rng));
        assert_eq!(noisy.points.len(), exact.points.len());
        let z: Vec<f64> = noisy.points.iter().map(|p| f64::from(p.z)).collect();
        let (mean, sd) = crate::eval::metrics::mean_std(&z);
        let want = f64::from(super::super::noise::kinect_sigma(0.95));
        assert!((mean + 0.05).abs() < 2e-4, "mean {mean}");
        assert!((sd / want - 1.0).abs() < 0.05, "sd {sd}, model {want}");
    }

    #[test]
    fn surfaces_outside_the_depth_range_are_not_measured() {
        let mut r = Renderer::new(Intrinsics::KINECT);
        let near = Isometry3::translation(0.0, 0.0, 0.3);
        assert!(
            r.render::<Xoshiro256PlusPlus>(&cube_model(), &near, None)
                .points
                .is_empty()
        );
        let far = Isometry3::translation(0.0, 0.0, 3.5);
        assert!(
            r.render::<Xoshiro256PlusPlus>(&cube_model(), &far, None)
                .points
                .is_empty()
        );
        assert!(r.depth().iter().all(|z| z.is_infinite()));
    }
}
