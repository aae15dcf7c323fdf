//! Preview PNGs of a segmentation: the frame's colours, each object tinted and outlined in
//! its own colour, optionally named (`lense scene --out`).

use std::path::Path;

use image::{Rgb, RgbImage};

use super::frame::Frame;
use super::segment::Segmentation;

/// Outline colours, one per object (cycled).
const PALETTE: [[u8; 3]; 8] = [
    [230, 25, 75],
    [60, 180, 75],
    [255, 225, 25],
    [0, 130, 200],
    [245, 130, 48],
    [145, 30, 180],
    [70, 240, 240],
    [240, 50, 230],
];

/// The colour of object `index` (1-based).
pub fn colour(index: u32) -> [u8; 3] {
    PALETTE[(index as usize).wrapping_sub(1) % PALETTE.len()]
}

/// Renders the preview: invalid pixels dark, objects tinted, object boundaries solid.
pub fn image(frame: &Frame, seg: &Segmentation) -> RgbImage {
    let (w, h) = (frame.width, frame.height);
    let mut img = RgbImage::new(w as u32, h as u32);
    for (i, px) in img.pixels_mut().enumerate() {
        let p = frame.points[i];
        let c = frame.colours[i];
        let valid = p.iter().all(|v| v.is_finite());
        let base = if valid {
            c
        } else {
            [c[0] / 4, c[1] / 4, c[2] / 4]
        };
        let l = seg.labels[i];
        *px = Rgb(if l == 0 {
            base
        } else {
            let k = colour(l);
            let border = [
                (i % w > 0).then(|| i - 1),
                (i % w + 1 < w).then(|| i + 1),
                i.checked_sub(w),
                (i + w < w * h).then_some(i + w),
            ]
            .into_iter()
            .any(|j| j.is_none_or(|j| seg.labels[j] != l));
            if border {
                k
            } else {
                [
                    ((u16::from(base[0]) + u16::from(k[0])) / 2) as u8,
                    ((u16::from(base[1]) + u16::from(k[1])) / 2) as u8,
                    ((u16::from(base[2]) + u16::from(k[2])) / 2) as u8,
                ]
            }
        });
    }
    img
}

/// Without the `plots` feature there is no font renderer: the names are not drawn.
#[cfg(not(feature = "plots"))]
fn draw_names(_: &mut RgbImage, _: &Segmentation, _: &[String], _: usize) -> Result<(), String> {
    Err("lense was built without `--features plots`".into())
}

/// Writes `names[k]` above object k + 1 (with its index), in the plots' TrueType font.
#[cfg(feature = "plots")]
fn draw_names(
    img: &mut RgbImage,
    seg: &Segmentation,
    names: &[String],
    w: usize,
) -> Result<(), String> {
    use plotters::prelude::*;
    crate::eval::plot::font()?;
    let (iw, ih) = img.dimensions();
    let root = BitMapBackend::with_buffer(img.as_mut(), (iw, ih)).into_drawing_area();
    for (object, name) in seg.objects.iter().zip(names) {
        let (mut u0, mut v0) = (usize::MAX, usize::MAX);
        for &i in &object.pixels {
            u0 = u0.min(i as usize % w);
            v0 = v0.min(i as usize / w);
        }
        let [r, g, b] = colour(object.index);
        let style = (crate::eval::plot::FAMILY, 16)
            .into_font()
            .color(&RGBColor(r, g, b));
        let at = (u0 as i32, v0.saturating_sub(17) as i32);
        root.draw(&Text::new(format!("{} {name}", object.index), at, style))
            .map_err(|e| e.to_string())?;
    }
    root.present().map_err(|e| e.to_string())
}

/// Writes the preview PNG; names are drawn when a font is found (otherwise a warning on
/// stderr says why they are missing).
pub fn write(
    path: &Path,
    frame: &Frame,
    seg: &Segmentation,
    names: &[String],
) -> anyhow::Result<()> {
    let mut img = image(frame, seg);
    if !names.is_empty()
        && let Err(e) = draw_names(&mut img, seg, names, frame.width)
    {
        eprintln!("{}: object names not drawn: {e}", path.display());
    }
    img.save(path)
        .map_err(|e| anyhow::anyhow!("writing {}: {e}", path.display()))
}
