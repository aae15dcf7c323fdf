//! A picture of what `lense synth` renders (issue 3, `--preview out.png`): for the first
//! instance of each category, a few views spread along its trajectory, each shown as the
//! colour image and the depth image (near = bright) cropped around the object at a fixed
//! scale, so the changes of distance and orientation along the rose are visible.

use std::path::Path;

use image::codecs::png::{CompressionType, FilterType, PngEncoder};
use image::{Rgb, RgbImage};
use rayon::prelude::*;

use super::{SynthConfig, SynthError, jobs, render_object};

/// Side of the square crop around the object, in camera pixels.
const CROP: usize = 176;
/// Camera pixels per preview pixel along each side.
const SHRINK: usize = 1;
/// Side of one tile in the preview.
const TILE: usize = CROP / SHRINK;
const COLOUR_BACKGROUND: [u8; 3] = [72, 80, 92];

/// Renders the preview: one row per category, `columns` views per row, each view a colour
/// tile followed by a depth tile.
pub fn preview_image(config: &SynthConfig, columns: usize) -> Result<RgbImage, SynthError> {
    let columns = columns.clamp(1, config.views.max(1));
    let firsts: Vec<_> = jobs(config)?
        .into_iter()
        .filter(|j| j.instance_index == 0)
        .collect();
    let rows: Vec<Vec<(RgbImage, RgbImage)>> = firsts
        .par_iter()
        .map(|job| {
            let wanted: Vec<usize> = (0..columns).map(|c| c * config.views / columns).collect();
            let mut tiles = Vec::with_capacity(columns);
            render_object(config, job, |view, _, renderer, model| {
                if wanted.contains(&view) {
                    let width = renderer.intrinsics().width as usize;
                    tiles.push(tiles_of(renderer.depth(), &renderer.colours(model), width));
                }
                Ok(())
            })?;
            Ok(tiles)
        })
        .collect::<Result<_, SynthError>>()?;
    let mut out = RgbImage::new(
        (2 * columns * TILE) as u32,
        (rows.len().max(1) * TILE) as u32,
    );
    for (r, row) in rows.iter().enumerate() {
        for (c, (colour, depth)) in row.iter().enumerate() {
            let (x, y) = ((2 * c * TILE) as i64, (r * TILE) as i64);
            image::imageops::replace(&mut out, colour, x, y);
            image::imageops::replace(&mut out, depth, x + TILE as i64, y);
        }
    }
    Ok(out)
}

/// Writes [`preview_image`] as a PNG (best compression: the picture is meant to be
/// committed next to the documentation).
pub fn write_preview(config: &SynthConfig, path: &Path, columns: usize) -> Result<(), SynthError> {
    let image = preview_image(config, columns)?;
    let fail = |cause| SynthError::Image {
        path: path.into(),
        cause,
    };
    let file = std::fs::File::create(path).map_err(|cause| SynthError::Io {
        path: path.into(),
        cause,
    })?;
    let encoder = PngEncoder::new_with_quality(
        std::io::BufWriter::new(file),
        CompressionType::Best,
        FilterType::Adaptive,
    );
    image.write_with_encoder(encoder).map_err(fail)
}

/// The colour and depth tiles of one view: a [`CROP`]-pixel square centred on the measured
/// pixels' centroid, each tile pixel the mean of its [`SHRINK`]² block's measured pixels.
fn tiles_of(depth: &[f32], colours: &[Option<[u8; 3]>], width: usize) -> (RgbImage, RgbImage) {
    let height = depth.len() / width.max(1);
    let measured = || depth.iter().enumerate().filter(|(_, z)| z.is_finite());
    let (mut su, mut sv, mut n, mut near, mut far) = (0.0, 0.0, 0.0, f32::MAX, f32::MIN);
    for (i, &z) in measured() {
        su += (i % width) as f64;
        sv += (i / width) as f64;
        n += 1.0;
        near = near.min(z);
        far = far.max(z);
    }
    let mut colour = RgbImage::from_pixel(TILE as u32, TILE as u32, Rgb(COLOUR_BACKGROUND));
    let mut shade = RgbImage::new(TILE as u32, TILE as u32);
    if n == 0.0 {
        return (colour, shade);
    }
    let left = (su / n) as i64 - CROP as i64 / 2;
    let top = (sv / n) as i64 - CROP as i64 / 2;
    let range = (far - near).max(1e-3);
    for ty in 0..TILE {
        for tx in 0..TILE {
            let (mut rgb, mut z, mut count) = ([0u32; 3], 0.0f32, 0u32);
            for dy in 0..SHRINK {
                for dx in 0..SHRINK {
                    let u = left + (tx * SHRINK + dx) as i64;
                    let v = top + (ty * SHRINK + dy) as i64;
                    if u < 0 || v < 0 || u >= width as i64 || v >= height as i64 {
                        continue;
                    }
                    let i = v as usize * width + u as usize;
                    if let (Some(&d), Some(Some(c))) = (depth.get(i), colours.get(i))
                        && d.is_finite()
                    {
                        for k in 0..3 {
                            rgb[k] += u32::from(c[k]);
                        }
                        z += d;
                        count += 1;
                    }
                }
            }
            if count * 2 >= (SHRINK * SHRINK) as u32 {
                colour.put_pixel(tx as u32, ty as u32, Rgb(rgb.map(|s| (s / count) as u8)));
                let g = (255.0 - 200.0 * (z / count as f32 - near) / range).clamp(0.0, 255.0) as u8;
                shade.put_pixel(tx as u32, ty as u32, Rgb([g, g, g]));
            }
        }
    }
    (colour, shade)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tiles_centre_the_object_and_shade_near_brighter() {
        // A 30×30 pixel patch around (400, 100): left half at 1.0 m red, right half 1.2 m.
        let (w, h) = (640, 480);
        let mut depth = vec![f32::INFINITY; w * h];
        let mut colours = vec![None; w * h];
        for v in 85..115 {
            for u in 385..415 {
                depth[v * w + u] = if u < 400 { 1.0 } else { 1.2 };
                colours[v * w + u] = Some([255, 0, 0]);
            }
        }
        let (colour, shade) = tiles_of(&depth, &colours, w);
        let mid = TILE as u32 / 2;
        assert_eq!(colour.get_pixel(mid - 2, mid).0, [255, 0, 0]);
        assert_eq!(colour.get_pixel(0, 0).0, COLOUR_BACKGROUND);
        assert_eq!(shade.get_pixel(mid - 2, mid).0, [255; 3]);
        assert_eq!(shade.get_pixel(mid + 2, mid).0, [55; 3]);
        assert_eq!(shade.get_pixel(0, 0).0, [0; 3]);
    }
}
