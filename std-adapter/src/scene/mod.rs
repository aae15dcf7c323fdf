//! Scenes: from a whole RGB-D frame to every object on the table.
//!
//! A [`Frame`] is read from an organized PCD, an unorganized PCD/PLY cloud (rasterised into a
//! virtual camera) or a depth + RGB image pair with pinhole intrinsics; [`segment()`] (or a
//! reusable [`Segmenter`]) finds the support plane and the objects on it, separating touching
//! and stacked objects at concave creases and joining the surfaces of containers (the steps
//! are in [`mod@segment`]); [`score`] and [`evaluate`] score a segmentation against
//! per-point ground truth as the PCL peer's scorer does; [`tabletop`] renders hand-made
//! frames for tests. Results on mOSD and the PCL frames: `SCENES.md`.
//!
//! **Why in the host crate, not `lense-core`.** The algorithm is heap-free in principle —
//! every buffer is one value per pixel, sized by the frame — but a 640 × 480 frame needs about
//! 35 bytes of scratch per pixel (integral images in f64, normals, labels: ~11 MB), three
//! orders of magnitude beyond the microcontrollers the core targets, whereas any robot
//! controller that receives RGB-D frames runs an operating system with `std`. The frame
//! readers (PCD/PLY/PNG/TIFF), the rasteriser and the evaluation need `std` anyway. So the
//! segmentation lives here; a [`Segmenter`] allocates its per-pixel scratch once and reuses
//! it for every frame of the same size.

pub mod evaluate;
pub mod frame;
pub mod preview;
pub mod score;
pub mod segment;
pub mod tabletop;

pub use frame::{Frame, FrameError, Intrinsics};
pub use segment::{Obb, Object, Params, Plane, Segmentation, Segmenter, segment};

/// The JSON of one object as `lense segment` prints it: index, points, centroid and the
/// oriented bounding box.
pub fn object_json(object: &Object) -> serde_json::Value {
    serde_json::json!({
        "index": object.index,
        "points": object.pixels.len(),
        "centroid": object.centroid,
        "obb": object.obb,
    })
}

/// The points of `object` in `frame`, with their colours: the object as a view, as the
/// recognisers take it.
pub fn object_view(frame: &Frame, object: &Object) -> Vec<lense_core::Point> {
    object
        .pixels
        .iter()
        .filter_map(|&i| {
            let (p, c) = (
                frame.points.get(i as usize)?,
                frame.colours.get(i as usize)?,
            );
            Some(lense_core::Point::xyz_rgb(
                p[0], p[1], p[2], c[0], c[1], c[2],
            ))
        })
        .collect()
}
