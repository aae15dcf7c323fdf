//! Hand-made tabletop frames: axis-aligned boxes on a table seen by a tilted pinhole camera,
//! ray-cast exactly (no noise), with the true object of every pixel. The plain test suite's
//! frames, whose answers can be worked out by hand.

use super::frame::Frame;

/// An axis-aligned box on (or above) the table, in table coordinates: x to the right,
/// z forward from the camera's foot, heights above the table, metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Block {
    /// Extent along x.
    pub x: (f32, f32),
    /// Extent along z.
    pub z: (f32, f32),
    /// Height of its bottom face.
    pub bottom: f32,
    /// Height of its top face.
    pub top: f32,
    /// Its ground-truth label (≥ 1).
    pub label: u32,
}

/// Renders `blocks` for a camera with focal length `focal` (pixels) and a `width` × `height`
/// image, 0.5 m above the table and looking down 30°. Returns the frame (grey points, NaN
/// where a ray hits nothing within 5 m) and the label of each pixel: 0 table, the block's
/// label, or 0 where nothing was hit.
pub fn render(blocks: &[Block], width: usize, height: usize, focal: f32) -> (Frame, Vec<u32>) {
    let tilt = 30f32.to_radians();
    let (c, s) = (tilt.cos(), tilt.sin());
    let (cx, cy) = ((width as f32 - 1.0) / 2.0, (height as f32 - 1.0) / 2.0);
    let mut points = Vec::with_capacity(width * height);
    let mut truth = Vec::with_capacity(width * height);
    for v in 0..height {
        for u in 0..width {
            // Ray in camera coordinates (y down), then in table coordinates (y down, the
            // table at y = 0.5).
            let d = [(u as f32 - cx) / focal, (v as f32 - cy) / focal, 1.0];
            let world = [d[0], c * d[1] + s * d[2], -s * d[1] + c * d[2]];
            let mut best = (f32::INFINITY, 0);
            if world[1] > 0.0 {
                best = (0.5 / world[1], 0);
            }
            for b in blocks {
                let lo = [b.x.0, 0.5 - b.top, b.z.0];
                let hi = [b.x.1, 0.5 - b.bottom, b.z.1];
                let (mut t0, mut t1) = (0.0f32, f32::INFINITY);
                for k in 0..3 {
                    let (a, e) = (lo[k] / world[k], hi[k] / world[k]);
                    t0 = t0.max(a.min(e));
                    t1 = t1.min(a.max(e));
                }
                if t0 <= t1 && t0 > 0.0 && t0 < best.0 {
                    best = (t0, b.label);
                }
            }
            if best.0 < 5.0 {
                let t = best.0;
                points.push([d[0] * t, d[1] * t, d[2] * t]);
                truth.push(best.1);
            } else {
                points.push([f32::NAN; 3]);
                truth.push(0);
            }
        }
    }
    let n = width * height;
    let source = points
        .iter()
        .enumerate()
        .map(|(i, p)| if p[0].is_finite() { i as u32 } else { u32::MAX })
        .collect();
    let frame = Frame {
        width,
        height,
        points,
        colours: vec![[200; 3]; n],
        focal,
        source,
        labels: None,
    };
    (frame, truth)
}
