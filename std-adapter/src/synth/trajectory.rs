//! The rose trajectory (paper §4.1, "Datasets"): to capture partial views "at various
//! scales", the object is moved along a rose curve r = A·cos(kθ) on the table in front of
//! the camera while it turns about its vertical axis, so successive views differ in
//! distance, apparent size and orientation.
//!
//! Frames: the object's own frame has z up; the camera frame is PCL's (x right, y down,
//! z forward). The camera looks down on the table at an elevation angle that also varies
//! along the path, so the object's top is seen from changing heights.

use std::f32::consts::{PI, TAU};

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};

/// A rose path on the table and how the object turns along it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RoseTrajectory {
    /// k of r = A·cos(kθ): the rose has k petals for odd k, 2k for even k.
    pub petals: u32,
    /// A: length of a petal on the table, metres.
    pub radius: f32,
    /// Distance from the camera to the rose's centre, metres.
    pub distance: f32,
    /// Camera elevation above the table plane, radians: it sweeps from the first to the
    /// second value and back along the path.
    pub elevation: [f32; 2],
    /// Whole turns of the object about its vertical axis over the path.
    pub turns: f32,
}

impl Default for RoseTrajectory {
    /// Three petals of 0.3 m around a point 1.1 m from the camera (depths ≈ 0.8–1.4 m, well
    /// inside the Kinect's range), elevation 20°–55°, two turns of the object.
    fn default() -> Self {
        RoseTrajectory {
            petals: 3,
            radius: 0.3,
            distance: 1.1,
            elevation: [20f32.to_radians(), 55f32.to_radians()],
            turns: 2.0,
        }
    }
}

impl RoseTrajectory {
    /// The object → camera pose at fraction `t` ∈ [0, 1) of the path: the object-frame
    /// point `anchor` (usually its bounding-box centre) rides on the rose, the object has
    /// turned by `yaw_offset` radians plus its share of [`RoseTrajectory::turns`].
    pub fn pose(&self, t: f32, anchor: [f32; 3], yaw_offset: f32) -> Isometry3<f32> {
        // An odd-petalled rose closes after θ = π, an even one after 2π.
        let period = if self.petals % 2 == 1 { PI } else { TAU };
        let theta = period * t;
        let r = self.radius * (self.petals as f32 * theta).cos();
        let on_table = Vector3::new(r * theta.cos(), r * theta.sin(), 0.0);
        let [e0, e1] = self.elevation;
        let elevation = e0 + (e1 - e0) * 0.5 * (1.0 - (TAU * t).cos());
        let yaw = yaw_offset + TAU * self.turns * t;

        // Table frame (x right, y away from the camera, z up) → level camera frame.
        let level = Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0);
        let table_to_camera =
            Rotation3::from_axis_angle(&Vector3::x_axis(), elevation).matrix() * level;
        let spin = Rotation3::from_axis_angle(&Vector3::z_axis(), yaw);
        let rotation = table_to_camera * spin.matrix();
        let position = table_to_camera * on_table + Vector3::new(0.0, 0.0, self.distance);
        let anchor = Vector3::new(anchor[0], anchor[1], anchor[2]);
        let translation = position - rotation * anchor;
        let rotation = UnitQuaternion::from_matrix(&rotation);
        Isometry3::from_parts(Translation3::from(translation), rotation)
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::Point3;

    use super::*;

    #[test]
    fn anchor_follows_the_rose_and_starts_at_the_petal_tip() {
        let rose = RoseTrajectory {
            elevation: [0.0, 0.0],
            ..RoseTrajectory::default()
        };
        let anchor = [0.1, -0.2, 0.05];
        let at = |t: f32| {
            rose.pose(t, anchor, 0.0)
                .transform_point(&Point3::from(anchor))
        };
        // θ = 0: r = A, straight to the right of the rose centre.
        let p0 = at(0.0);
        assert!((p0 - Point3::new(0.3, 0.0, 1.1)).norm() < 1e-5, "{p0}");
        // θ = π/6 (t = 1/6) is where cos(3θ) = 0: back at the centre.
        let p = at(1.0 / 6.0);
        assert!((p - Point3::new(0.0, 0.0, 1.1)).norm() < 1e-5, "{p}");
        // θ = π/3: r = -A at 60°, i.e. A at 240°: left and nearer the camera.
        let p = at(1.0 / 3.0);
        let expect = Point3::new(-0.3 * 0.5, 0.0, 1.1 - 0.3 * (3f32.sqrt() / 2.0));
        assert!((p - expect).norm() < 1e-5, "{p}");
    }

    #[test]
    fn object_up_tilts_towards_the_camera_with_elevation() {
        let rose = RoseTrajectory::default();
        let pose = rose.pose(0.5, [0.0; 3], 0.0);
        let up = pose.rotation * Vector3::z();
        let e = rose.elevation[1];
        // At t = 1/2 the elevation is at its maximum: up = (0, -cos e, -sin e).
        assert!(
            (up - Vector3::new(0.0, -e.cos(), -e.sin())).norm() < 1e-5,
            "{up}"
        );
    }

    #[test]
    fn views_along_the_path_differ_in_distance_and_orientation() {
        let rose = RoseTrajectory::default();
        let poses: Vec<_> = (0..20)
            .map(|i| rose.pose(i as f32 / 20.0, [0.0; 3], 0.3))
            .collect();
        let depths: Vec<f32> = poses.iter().map(|p| p.translation.vector.z).collect();
        let (lo, hi) = depths
            .iter()
            .fold((f32::MAX, f32::MIN), |(a, b), &z| (a.min(z), b.max(z)));
        assert!(hi - lo > 0.25, "{lo}..{hi}");
        assert!(lo > 0.4 && hi < 3.0);
        for pair in poses.windows(2) {
            assert!(pair[0].rotation.angle_to(&pair[1].rotation) > 0.1);
        }
    }
}
