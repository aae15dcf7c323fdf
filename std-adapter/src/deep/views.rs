//! Owned OrthographicNet views: [`lense_core::geometry::views::render`] into heap buffers, the six
//! images (three grey, three RGB) as [`RgbImage`]s for a CNN, and a mosaic for people.

use super::DeepError;
use image::RgbImage;
use lense_core::Cloud;
use lense_core::geometry::views::{self, ViewBuffers, ViewParams, ViewSummary};

/// The rendered views of one object.
#[derive(Debug, Clone)]
pub struct RenderedViews {
    /// Resolution n of each image.
    pub resolution: usize,
    /// Three n × n grey images (YoZ, XoZ, XoY).
    pub grey: Vec<u8>,
    /// Three n × n RGB images (YoZ, XoZ, XoY).
    pub rgb: Vec<u8>,
    /// What the renderer decided.
    pub summary: ViewSummary,
}

impl RenderedViews {
    /// Renders `cloud` with `params`.
    pub fn render(cloud: &Cloud<'_>, params: &ViewParams) -> Result<Self, DeepError> {
        let mut grey = vec![0u8; params.grey_len()];
        let mut rgb = vec![0u8; params.rgb_len()];
        let mut scratch = vec![0f32; params.scratch_len()];
        let buffers = ViewBuffers {
            grey: &mut grey,
            rgb: &mut rgb,
            scratch: &mut scratch,
        };
        let summary = views::render(cloud, params, buffers).map_err(DeepError::Views)?;
        Ok(RenderedViews {
            resolution: params.resolution,
            grey,
            rgb,
            summary,
        })
    }

    /// The six images in CNN order: grey YoZ, XoZ, XoY, then RGB YoZ, XoZ, XoY. Grey images
    /// are copied into all three channels.
    pub fn images(&self) -> Vec<RgbImage> {
        let n = self.resolution;
        let side = u32::try_from(n).unwrap_or(u32::MAX);
        let grey = self
            .grey
            .chunks_exact(n * n)
            .map(|g| g.iter().flat_map(|&v| [v, v, v]).collect());
        let rgb = self.rgb.chunks_exact(3 * n * n).map(<[u8]>::to_vec);
        grey.chain(rgb)
            .filter_map(|data: Vec<u8>| RgbImage::from_raw(side, side, data))
            .collect()
    }

    /// The six images side by side, grey row above RGB row, `gap` white pixels apart.
    pub fn mosaic(&self, gap: u32) -> RgbImage {
        let images = self.images();
        let side = u32::try_from(self.resolution).unwrap_or(u32::MAX);
        let step = side + gap;
        let mut out = RgbImage::from_pixel(3 * step + gap, 2 * step + gap, image::Rgb([255; 3]));
        for (i, img) in (0u32..).zip(&images) {
            let (x, y) = (gap + (i % 3) * step, gap + (i / 3) * step);
            image::imageops::replace(&mut out, img, i64::from(x), i64::from(y));
        }
        out
    }
}
