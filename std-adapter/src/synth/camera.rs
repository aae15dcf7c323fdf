//! The virtual RGB-D camera: pinhole intrinsics of a Kinect-like sensor (issue 3: 640×480,
//! focal ≈ 525 px, depth range 0.4–3 m), projection and back-projection in the camera
//! frame used by PCL/OpenNI (x right, y down, z forward, metres, pixel `(u, v)` = column,
//! row of the pixel centre).

/// Pinhole intrinsics and the valid depth range of a depth camera.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Intrinsics {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Horizontal focal length in pixels.
    pub fx: f32,
    /// Vertical focal length in pixels.
    pub fy: f32,
    /// Principal point column (pixel centres are at integer columns).
    pub cx: f32,
    /// Principal point row.
    pub cy: f32,
    /// Nearest depth the sensor measures, metres; closer surfaces give no point.
    pub min_depth: f32,
    /// Farthest depth the sensor measures, metres.
    pub max_depth: f32,
}

impl Intrinsics {
    /// The Microsoft Kinect v1 defaults of OpenNI/PCL: 640×480, f = 525 px, principal point
    /// at the image centre, depth measured from 0.4 m to 3 m.
    pub const KINECT: Intrinsics = Intrinsics {
        width: 640,
        height: 480,
        fx: 525.0,
        fy: 525.0,
        cx: 319.5,
        cy: 239.5,
        min_depth: 0.4,
        max_depth: 3.0,
    };

    /// The continuous pixel coordinates `(u, v)` of a camera-frame point, or `None` behind
    /// the camera (z ≤ 0). The point may project outside the image.
    pub fn project(&self, p: [f32; 3]) -> Option<[f32; 2]> {
        let [x, y, z] = p;
        (z > 0.0).then(|| [self.fx * x / z + self.cx, self.fy * y / z + self.cy])
    }

    /// The camera-frame point seen at pixel `(u, v)` with depth `z` (the inverse of
    /// [`Intrinsics::project`]).
    pub fn back_project(&self, u: f32, v: f32, z: f32) -> [f32; 3] {
        [(u - self.cx) * z / self.fx, (v - self.cy) * z / self.fy, z]
    }

    /// Whether the sensor reports a depth `z` (inside `[min_depth, max_depth]`).
    pub fn measures(&self, z: f32) -> bool {
        (self.min_depth..=self.max_depth).contains(&z)
    }

    /// Number of pixels of an image.
    pub fn pixel_count(&self) -> usize {
        self.width as usize * self.height as usize
    }
}

impl Default for Intrinsics {
    fn default() -> Self {
        Intrinsics::KINECT
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn back_projection_matches_hand_values() {
        let k = Intrinsics::KINECT;
        // Column 845 is 525.5 px right of the centre: at 2 m that is 525.5 · 2 / 525 m.
        let p = k.back_project(845.0, 239.5, 2.0);
        assert!((p[0] - 2.001_904_8).abs() < 1e-6, "{p:?}");
        assert_eq!(p[1], 0.0);
        assert_eq!(p[2], 2.0);
        let q = k.back_project(0.0, 0.0, 1.0);
        assert!((q[0] + 319.5 / 525.0).abs() < 1e-7 && (q[1] + 239.5 / 525.0).abs() < 1e-7);
    }

    #[test]
    fn projection_inverts_back_projection() {
        let k = Intrinsics::KINECT;
        let uv = k.project(k.back_project(100.25, 400.75, 1.3)).unwrap();
        assert!(
            (uv[0] - 100.25).abs() < 1e-3 && (uv[1] - 400.75).abs() < 1e-3,
            "{uv:?}"
        );
        assert_eq!(k.project([0.0, 0.0, -1.0]), None);
    }

    #[test]
    fn depth_range_is_inclusive() {
        let k = Intrinsics::KINECT;
        assert!(k.measures(0.4) && k.measures(3.0) && k.measures(1.0));
        assert!(!k.measures(0.39) && !k.measures(3.01) && !k.measures(f32::NAN));
    }
}
