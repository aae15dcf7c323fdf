//! Frames: a whole sensor image as an organized grid of points, whatever it was read from —
//! an organized PCD, an unorganized PCD/PLY cloud (rasterised from its viewpoint), or a depth
//! image with an RGB image and pinhole intrinsics.
//!
//! Every input point keeps its place: [`Frame::source`] maps each point of the input file,
//! in file order, to its pixel, so labels found on the grid go back to the file's points
//! (`lense segment --labels`).

use std::path::{Path, PathBuf};

use thiserror::Error;

use crate::io::{self, IoError, pcd};

/// Largest frame accepted, in pixels (and in points of an unorganized cloud): 2²³ ≈ 8.4
/// million, a 4K depth image (3840 × 2160); beyond that a frame is refused with an error
/// rather than ground through (segmentation needs ~35 bytes of scratch per pixel).
pub const MAX_PIXELS: usize = 1 << 23;

/// Pinhole intrinsics of a depth camera: pixel (u, v) with depth z is the point
/// ((u − cx)·z/fx, (v − cy)·z/fy, z); `depth_scale` converts the depth image's integers to
/// metres (0.001 for millimetres).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Intrinsics {
    /// Focal length along u, pixels.
    pub fx: f32,
    /// Focal length along v, pixels.
    pub fy: f32,
    /// Principal point u, pixels.
    pub cx: f32,
    /// Principal point v, pixels.
    pub cy: f32,
    /// Metres per depth unit.
    #[serde(default = "default_depth_scale")]
    pub depth_scale: f32,
}

fn default_depth_scale() -> f32 {
    0.001
}

impl Intrinsics {
    /// Checks that the values describe a camera of a `width` × `height` image: focal lengths
    /// finite in (1, 100 000) px, principal point finite within twice the image, depth scale
    /// finite in (0, 1] m.
    pub fn check(&self, width: usize, height: usize) -> Result<(), FrameError> {
        let bad = |what: &str| Err(FrameError::Intrinsics(what.to_string()));
        let ok_f = |f: f32| f.is_finite() && f > 1.0 && f < 1e5;
        if !ok_f(self.fx) || !ok_f(self.fy) {
            return bad(&format!(
                "focal lengths fx = {}, fy = {} must be in (1, 100000) pixels",
                self.fx, self.fy
            ));
        }
        let (w, h) = (width as f32, height as f32);
        if !(self.cx.is_finite() && self.cy.is_finite())
            || self.cx.abs() > 2.0 * w
            || self.cy.abs() > 2.0 * h
        {
            return bad(&format!(
                "principal point ({}, {}) is far outside the {width} x {height} image",
                self.cx, self.cy
            ));
        }
        if !(self.depth_scale.is_finite() && self.depth_scale > 0.0 && self.depth_scale <= 1.0) {
            return bad(&format!(
                "depth scale {} must be in (0, 1] metres per unit",
                self.depth_scale
            ));
        }
        Ok(())
    }

    /// Reads a small TOML file with `fx`, `fy`, `cx`, `cy` and optionally `depth_scale`.
    pub fn read(path: &Path) -> Result<Self, FrameError> {
        let text = std::fs::read_to_string(path).map_err(|cause| FrameError::File {
            path: path.into(),
            problem: cause.to_string(),
        })?;
        toml::from_str(&text).map_err(|cause| FrameError::File {
            path: path.into(),
            problem: format!("not an intrinsics file (fx, fy, cx, cy, depth_scale): {cause}"),
        })
    }
}

/// A frame could not be built; each message names the file or value at fault.
#[derive(Debug, Error)]
pub enum FrameError {
    /// The point-cloud file could not be read.
    #[error(transparent)]
    Cloud(#[from] IoError),
    /// An image or config file could not be read or is unusable.
    #[error("{}: {problem}", path.display())]
    File {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        problem: String,
    },
    /// The depth and RGB images differ in size.
    #[error("depth image {depth_w} x {depth_h} and RGB image {rgb_w} x {rgb_h} differ in size")]
    SizeMismatch {
        /// Depth width.
        depth_w: usize,
        /// Depth height.
        depth_h: usize,
        /// RGB width.
        rgb_w: usize,
        /// RGB height.
        rgb_h: usize,
    },
    /// The intrinsics are missing or absurd.
    #[error("intrinsics: {0}")]
    Intrinsics(String),
    /// The frame is larger than [`MAX_PIXELS`] or has no points.
    #[error("{0}")]
    Size(String),
}

/// An organized frame: `width × height` pixels, each with a point (NaN where the sensor saw
/// nothing) and a colour.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Pixels per row.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Point of each pixel, row-major, metres; NaN coordinates where invalid.
    pub points: Vec<[f32; 3]>,
    /// Colour of each pixel (r, g, b).
    pub colours: Vec<[u8; 3]>,
    /// Focal length in pixels (given, or estimated from the points), for depth-dependent
    /// neighbourhood sizes.
    pub focal: f32,
    /// For each point of the input, in input order, its pixel (`u32::MAX`: the point was
    /// not finite or behind the camera). When an unorganized cloud is rasterised, several
    /// points can share a pixel: the nearest gives the pixel its coordinates, and the others
    /// take the pixel's result.
    pub source: Vec<u32>,
    /// The input's per-point `label` field, in input order (ground truth), if any.
    pub labels: Option<Vec<u32>>,
}

impl Frame {
    /// Number of pixels.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Whether the frame has no pixels.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// The frame as an organized binary PCD (`x y z rgb [label]`, PCL's `PointXYZRGB`
    /// layout, NaN where invalid), with `labels` (one per pixel) as a `label` field.
    pub fn to_pcd_bytes(&self, labels: Option<&[u32]>) -> Result<Vec<u8>, FrameError> {
        let n = self.len();
        if labels.is_some_and(|l| l.len() != n) {
            return Err(FrameError::Size(format!(
                "{} labels for a frame of {n} pixels",
                labels.map_or(0, <[u32]>::len)
            )));
        }
        let (fields, sizes, types, counts) = match labels {
            Some(_) => ("x y z rgb label", "4 4 4 4 4", "F F F U U", "1 1 1 1 1"),
            None => ("x y z rgb", "4 4 4 4", "F F F U", "1 1 1 1"),
        };
        let mut out = format!(
            "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS {fields}\nSIZE {sizes}\nTYPE {types}\nCOUNT {counts}\nWIDTH {}\nHEIGHT {}\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {n}\nDATA binary\n",
            self.width, self.height
        )
        .into_bytes();
        for (i, (p, c)) in self.points.iter().zip(&self.colours).enumerate() {
            for v in p {
                out.extend_from_slice(&v.to_le_bytes());
            }
            let rgb = (u32::from(c[0]) << 16) | (u32::from(c[1]) << 8) | u32::from(c[2]);
            out.extend_from_slice(&rgb.to_le_bytes());
            if let Some(l) = labels.and_then(|l| l.get(i)) {
                out.extend_from_slice(&l.to_le_bytes());
            }
        }
        Ok(out)
    }

    /// Reads a frame from a `.pcd` (organized or not) or `.ply` file.
    pub fn read(path: &Path) -> Result<Self, FrameError> {
        let bytes = std::fs::read(path).map_err(|cause| IoError::Os {
            path: path.into(),
            cause,
        })?;
        Self::parse(path, &bytes)
    }

    /// Parses the bytes of a frame file named `path` (its extension, `.pcd` or `.ply`,
    /// chooses the format; it is quoted in errors and need not exist, e.g. a request body).
    pub fn parse(path: &Path, bytes: &[u8]) -> Result<Self, FrameError> {
        let is_pcd = path
            .extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| e.eq_ignore_ascii_case("pcd"));
        if is_pcd {
            let raw = pcd::parse_frame(bytes).map_err(|cause| IoError::Pcd {
                path: path.into(),
                cause,
            })?;
            let points: Vec<[f32; 3]> = raw.cloud.points.iter().map(|p| [p.x, p.y, p.z]).collect();
            let colours: Vec<[u8; 3]> = raw.cloud.points.iter().map(|p| [p.r, p.g, p.b]).collect();
            if raw.height > 1 {
                Self::organized(raw.width, raw.height, points, colours, None, raw.labels)
            } else {
                Self::unorganized(&points, &colours, raw.labels)
            }
        } else {
            let cloud = io::parse_cloud(path, bytes)?;
            let points: Vec<[f32; 3]> = cloud.points.iter().map(|p| [p.x, p.y, p.z]).collect();
            let colours: Vec<[u8; 3]> = cloud.points.iter().map(|p| [p.r, p.g, p.b]).collect();
            Self::unorganized(&points, &colours, None)
        }
        .map_err(|e| match e {
            FrameError::Size(problem) => FrameError::File {
                path: path.into(),
                problem,
            },
            other => other,
        })
    }

    /// A frame from a 16-bit depth image (PNG or TIFF; 0 = no depth) and optionally an 8-bit
    /// RGB image of the same size, back-projected with `intrinsics`.
    pub fn from_depth_image(
        depth: &Path,
        rgb: Option<&Path>,
        intrinsics: &Intrinsics,
    ) -> Result<Self, FrameError> {
        let open = |path: &Path| {
            image::ImageReader::open(path)
                .and_then(|r| r.with_guessed_format())
                .map_err(|e| e.to_string())
                .and_then(|r| {
                    let (w, h) = r.into_dimensions().map_err(|e| e.to_string())?;
                    if (w as usize) * (h as usize) > MAX_PIXELS {
                        return Err(format!(
                            "{w} x {h} image exceeds the {MAX_PIXELS}-pixel limit"
                        ));
                    }
                    image::open(path).map_err(|e| e.to_string())
                })
                .map_err(|problem| FrameError::File {
                    path: path.into(),
                    problem,
                })
        };
        let image = open(depth)?;
        if !matches!(
            image.color(),
            image::ColorType::L16 | image::ColorType::La16 | image::ColorType::Rgb16
        ) {
            return Err(FrameError::File {
                path: depth.into(),
                problem: format!(
                    "a depth image must have 16-bit samples, this one is {:?}",
                    image.color()
                ),
            });
        }
        let depth_image = image.to_luma16();
        let (w, h) = (depth_image.width() as usize, depth_image.height() as usize);
        intrinsics.check(w, h)?;
        let colours: Vec<[u8; 3]> = match rgb {
            Some(path) => {
                let rgb_image = open(path)?.to_rgb8();
                let (rw, rh) = (rgb_image.width() as usize, rgb_image.height() as usize);
                if (rw, rh) != (w, h) {
                    return Err(FrameError::SizeMismatch {
                        depth_w: w,
                        depth_h: h,
                        rgb_w: rw,
                        rgb_h: rh,
                    });
                }
                rgb_image.pixels().map(|p| p.0).collect()
            }
            None => vec![[128; 3]; w * h],
        };
        let k = intrinsics;
        let points = depth_image
            .pixels()
            .enumerate()
            .map(|(i, d)| {
                if d.0[0] == 0 {
                    return [f32::NAN; 3];
                }
                let z = f32::from(d.0[0]) * k.depth_scale;
                let (u, v) = ((i % w) as f32, (i / w) as f32);
                [(u - k.cx) * z / k.fx, (v - k.cy) * z / k.fy, z]
            })
            .collect();
        Self::organized(w, h, points, colours, Some((k.fx + k.fy) / 2.0), None)
    }

    /// An organized frame from its row-major points and colours; `focal` is estimated from
    /// the points when `None`.
    pub fn organized(
        width: usize,
        height: usize,
        points: Vec<[f32; 3]>,
        colours: Vec<[u8; 3]>,
        focal: Option<f32>,
        labels: Option<Vec<u32>>,
    ) -> Result<Self, FrameError> {
        let n = width.saturating_mul(height);
        if n > MAX_PIXELS {
            return Err(FrameError::Size(format!(
                "{width} x {height} frame exceeds the {MAX_PIXELS}-pixel limit"
            )));
        }
        if points.len() != n || colours.len() != n {
            return Err(FrameError::Size(format!(
                "{width} x {height} frame given {} points and {} colours",
                points.len(),
                colours.len()
            )));
        }
        let focal = focal.unwrap_or_else(|| estimate_focal(width, &points));
        let source = (0..n as u32)
            .map(|i| {
                let p = points[i as usize];
                if p.iter().all(|c| c.is_finite()) {
                    i
                } else {
                    u32::MAX
                }
            })
            .collect();
        Ok(Frame {
            width,
            height,
            points,
            colours,
            focal,
            source,
            labels,
        })
    }

    /// An unorganized cloud rasterised into a virtual pinhole camera at the origin looking
    /// along +z (or −z when most points lie behind, as in flipped frames): about one pixel
    /// per point, the nearest point of a pixel giving its coordinates.
    pub fn unorganized(
        points: &[[f32; 3]],
        colours: &[[u8; 3]],
        labels: Option<Vec<u32>>,
    ) -> Result<Self, FrameError> {
        if points.len() > MAX_PIXELS {
            return Err(FrameError::Size(format!(
                "{} points exceed the {MAX_PIXELS}-point limit",
                points.len()
            )));
        }
        let finite = |p: &[f32; 3]| p.iter().all(|c| c.is_finite());
        let behind = points.iter().filter(|p| finite(p) && p[2] < 0.0).count();
        let ahead = points.iter().filter(|p| finite(p) && p[2] > 0.0).count();
        let sign = if behind > ahead { -1.0 } else { 1.0 };
        // Angular extent of the points in front of the camera.
        let (mut lo, mut hi) = ([f32::INFINITY; 2], [f32::NEG_INFINITY; 2]);
        let mut count = 0usize;
        for p in points.iter().filter(|p| finite(p)) {
            let z = p[2] * sign;
            if z <= 1e-3 {
                continue;
            }
            let t = [p[0] / z, p[1] / z];
            for k in 0..2 {
                lo[k] = lo[k].min(t[k]);
                hi[k] = hi[k].max(t[k]);
            }
            count += 1;
        }
        if count < 3 || !(hi[0] > lo[0] && hi[1] > lo[1]) {
            return Err(FrameError::Size(format!(
                "no points in front of the camera to rasterise ({count} of {})",
                points.len()
            )));
        }
        let (span_u, span_v) = (hi[0] - lo[0], hi[1] - lo[1]);
        // About one pixel per point, at most 2048 pixels a side.
        let focal = ((count as f32 / (span_u * span_v)).sqrt())
            .min(2047.0 / span_u)
            .min(2047.0 / span_v)
            .max(1.0);
        let width = ((span_u * focal) as usize + 1).max(1);
        let height = ((span_v * focal) as usize + 1).max(1);
        let n = width * height;
        let mut grid = vec![[f32::NAN; 3]; n];
        let mut grid_colours = vec![[0u8; 3]; n];
        let mut owner = vec![u32::MAX; n];
        let mut pixel_of = vec![u32::MAX; points.len()];
        for (i, p) in points.iter().enumerate() {
            let z = p[2] * sign;
            if !finite(p) || z <= 1e-3 {
                continue;
            }
            let u = (((p[0] / z - lo[0]) * focal) as usize).min(width - 1);
            let v = (((p[1] / z - lo[1]) * focal) as usize).min(height - 1);
            let px = v * width + u;
            pixel_of[i] = px as u32;
            let nearer = match owner[px] {
                u32::MAX => true,
                o => z < points[o as usize][2] * sign,
            };
            if nearer {
                owner[px] = i as u32;
                grid[px] = *p;
                grid_colours[px] = colours.get(i).copied().unwrap_or([128; 3]);
            }
        }
        Ok(Frame {
            width,
            height,
            points: grid,
            colours: grid_colours,
            focal,
            source: pixel_of,
            labels,
        })
    }
}

/// Focal length in pixels estimated from an organized frame's points: the median over
/// horizontally adjacent valid pixels of range / spacing (525 for a Kinect), 525 when too
/// few pixels are valid.
fn estimate_focal(width: usize, points: &[[f32; 3]]) -> f32 {
    let mut ratios = Vec::new();
    let step = (points.len() / 4000).max(1);
    for i in (0..points.len().saturating_sub(1)).step_by(step) {
        if (i + 1) % width == 0 {
            continue;
        }
        let (a, b) = (points[i], points[i + 1]);
        if !(a.iter().chain(b.iter()).all(|c| c.is_finite())) {
            continue;
        }
        let d = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
        let z = a[2].abs();
        if d > 1e-6 && z > 1e-3 {
            ratios.push(z / d);
        }
    }
    if ratios.len() < 10 {
        return 525.0;
    }
    let mid = ratios.len() / 2;
    let (_, m, _) = ratios.select_nth_unstable_by(mid, f32::total_cmp);
    *m
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refuses_oversized_frames_before_allocating() {
        let err = Frame::organized(4000, 2500, Vec::new(), Vec::new(), None, None).unwrap_err();
        assert!(
            err.to_string().contains("exceeds the 8388608-pixel limit"),
            "{err}"
        );
        let err =
            Frame::organized(4, 3, vec![[0.0; 3]; 11], vec![[0; 3]; 12], None, None).unwrap_err();
        assert!(err.to_string().contains("given 11 points"), "{err}");
    }

    #[test]
    fn ten_million_unorganized_points_are_refused_not_rasterised() {
        let n = 10_000_000;
        let err = Frame::unorganized(&vec![[0.1, 0.2, 1.0]; n], &vec![[0; 3]; n], None)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("10000000 points exceed the 8388608-point limit"),
            "{err}"
        );
    }

    #[test]
    fn intrinsics_must_be_sane() {
        let good = Intrinsics {
            fx: 525.0,
            fy: 525.0,
            cx: 319.5,
            cy: 239.5,
            depth_scale: 0.001,
        };
        good.check(640, 480).unwrap();
        for (bad, what) in [
            (Intrinsics { fx: 0.0, ..good }, "focal lengths"),
            (
                Intrinsics {
                    fy: f32::NAN,
                    ..good
                },
                "focal lengths",
            ),
            (Intrinsics { cx: 1e6, ..good }, "principal point"),
            (
                Intrinsics {
                    depth_scale: -1.0,
                    ..good
                },
                "depth scale",
            ),
        ] {
            let err = bad.check(640, 480).unwrap_err().to_string();
            assert!(err.contains(what), "{err}");
        }
    }

    #[test]
    fn depth_and_rgb_images_must_agree_in_size() {
        let dir = tempfile::tempdir().unwrap();
        let depth = dir.path().join("d.png");
        let rgb = dir.path().join("c.png");
        let mut d = image::ImageBuffer::<image::Luma<u16>, Vec<u16>>::new(8, 6);
        d.put_pixel(2, 3, image::Luma([1000]));
        d.save(&depth).unwrap();
        image::RgbImage::new(8, 5).save(&rgb).unwrap();
        let k = Intrinsics {
            fx: 5.0,
            fy: 5.0,
            cx: 3.5,
            cy: 2.5,
            depth_scale: 0.001,
        };
        let err = Frame::from_depth_image(&depth, Some(&rgb), &k)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("depth image 8 x 6 and RGB image 8 x 5 differ"),
            "{err}"
        );
        // Alone, the depth image back-projects: pixel (2, 3) at 1 m.
        let f = Frame::from_depth_image(&depth, None, &k).unwrap();
        let p = f.points[3 * 8 + 2];
        assert!(
            (p[0] - (2.0 - 3.5) / 5.0).abs() < 1e-6 && (p[1] - 0.1).abs() < 1e-6 && p[2] == 1.0
        );
        assert_eq!(f.points.iter().filter(|p| p[0].is_finite()).count(), 1);
        // An 8-bit image is not a depth image.
        let err = Frame::from_depth_image(&rgb, None, &k)
            .unwrap_err()
            .to_string();
        assert!(err.contains("16-bit"), "{err}");
    }

    #[test]
    fn pcd_round_trip_keeps_the_grid_and_labels() {
        let (frame, truth) = crate::scene::tabletop::render(&[], 16, 12, 13.0);
        let bytes = frame.to_pcd_bytes(Some(&truth)).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("f.pcd");
        std::fs::write(&path, bytes).unwrap();
        let back = Frame::read(&path).unwrap();
        assert_eq!((back.width, back.height), (16, 12));
        assert_eq!(back.labels.as_deref(), Some(truth.as_slice()));
        for (a, b) in back.points.iter().zip(&frame.points) {
            assert!(a == b || (a[0].is_nan() && b[0].is_nan()));
        }
    }

    #[test]
    fn ascii_frame_with_any_layout_keeps_nan_pixels_and_labels() {
        // 2 x 2 organized, label first, a padding field, one NaN pixel, colour as rgba.
        let text = "VERSION 0.7\nFIELDS label _ x y z rgba\nSIZE 4 2 4 4 4 4\nTYPE U I F F F U\n\
                    COUNT 1 1 1 1 1 1\nWIDTH 2\nHEIGHT 2\nPOINTS 4\nDATA ascii\n\
                    1 0 0 0 1 255\n20 0 0.1 0 1 65280\n0 0 nan nan nan 0\n31 0 0.1 0.1 1 16711680\n";
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("f.pcd");
        std::fs::write(&path, text).unwrap();
        let f = Frame::read(&path).unwrap();
        assert_eq!((f.width, f.height, f.len()), (2, 2, 4));
        assert_eq!(f.labels, Some(vec![1, 20, 0, 31]));
        assert!(f.points[2][0].is_nan());
        assert_eq!(f.source, vec![0, 1, u32::MAX, 3]);
        assert_eq!(f.colours[0], [0, 0, 255]);
        assert_eq!(f.colours[3], [255, 0, 0]);
    }

    #[test]
    fn unorganized_clouds_are_rasterised_one_pixel_per_point() {
        // A 20 x 20 grid of points on a plane 1 m ahead, shuffled order, one duplicate behind.
        let mut pts: Vec<[f32; 3]> = (0..400)
            .map(|i| {
                [
                    ((i * 7) % 20) as f32 * 0.01,
                    ((i * 7) / 20 % 20) as f32 * 0.01,
                    1.0,
                ]
            })
            .collect();
        pts.push([0.0, 0.0, 1.5]);
        pts.push([f32::NAN, 0.0, 1.0]);
        let f = Frame::unorganized(&pts, &vec![[9; 3]; pts.len()], None).unwrap();
        assert_eq!(f.source.len(), 402);
        assert_eq!(f.source[401], u32::MAX);
        let hits = f.points.iter().filter(|p| p[0].is_finite()).count();
        assert!(hits > 300, "{hits} of {} pixels", f.len());
        // Every finite point maps to a pixel holding a point no farther than itself.
        for (p, &px) in pts.iter().zip(&f.source).take(401) {
            assert!(f.points[px as usize][2] <= p[2]);
        }
        assert!(Frame::unorganized(&[[0.0, 0.0, -0.0]], &[[0; 3]], None).is_err());
    }
}
