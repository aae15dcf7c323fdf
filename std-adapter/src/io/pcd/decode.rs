//! PCD data sections into a [`PointCloud`]: the fields lense uses are located once, then read
//! per point from text columns or from packed bytes (point-major or field-major).

use lense_core::Point;

use super::header::{Field, Header, Kind};
use super::{Encoding, PcdError};
use crate::bounded_read::excerpt;
use crate::io::{PointCloud, lzf};

/// Largest output an LZF stream can give per input byte: a 3-byte back reference yields at
/// most 264 bytes. Bounds the buffer a `binary_compressed` header may ask for.
const LZF_MAX_RATIO: usize = 88;

/// Where one value is: for packed data the byte `start + i × stride` holds point i's value.
#[derive(Debug, Clone, Copy)]
struct Slot {
    kind: Kind,
    size: usize,
    start: usize,
    stride: usize,
    column: usize,
}

/// The fields lense reads.
struct Layout {
    xyz: [Slot; 3],
    rgb: Option<Slot>,
    normal: Option<[Slot; 3]>,
    curvature: Option<Slot>,
    label: Option<Slot>,
}

impl Layout {
    /// Locates the fields; `field_major` selects the `binary_compressed` arrangement.
    fn new(header: &Header, field_major: bool) -> Result<Self, PcdError> {
        let slot = |f: &Field| Slot {
            kind: f.kind,
            size: f.size,
            start: if field_major {
                f.offset * header.points
            } else {
                f.offset
            },
            stride: if field_major {
                f.size * f.count
            } else {
                header.point_size
            },
            column: f.column,
        };
        let get = |name: &str| header.field(name).map(slot);
        let three = |names: [&str; 3]| -> Option<[Slot; 3]> {
            Some([get(names[0])?, get(names[1])?, get(names[2])?])
        };
        let xyz = three(["x", "y", "z"]).ok_or_else(|| PcdError::Field {
            field: "x".into(),
            problem: "x, y and z are required".into(),
        })?;
        let rgb = header.field("rgb").or_else(|| header.field("rgba"));
        if let Some(f) = rgb
            && f.size != 4
        {
            return Err(PcdError::Field {
                field: f.name.clone(),
                problem: format!("colour must be 4 bytes, SIZE is {}", f.size),
            });
        }
        Ok(Layout {
            xyz,
            rgb: rgb.map(slot),
            normal: three(["normal_x", "normal_y", "normal_z"]),
            curvature: get("curvature"),
            label: get("label"),
        })
    }
}

/// What to keep of the data section.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Keep {
    /// The finite points only (an object view).
    Finite,
    /// Every point in file order, non-finite ones with NaN coordinates, and the `label`
    /// field when present (a whole frame, see [`super::parse_frame`]).
    All,
}

/// Accumulates the points and their attributes.
struct Builder {
    cloud: PointCloud,
    keep: Keep,
    labels: Option<Vec<u32>>,
}

impl Builder {
    fn new(layout: &Layout, capacity: usize, viewpoint: [f32; 7], keep: Keep) -> Self {
        let cloud = PointCloud {
            points: Vec::with_capacity(capacity),
            normals: layout.normal.map(|_| Vec::with_capacity(capacity)),
            curvatures: layout.curvature.map(|_| Vec::with_capacity(capacity)),
            viewpoint: [viewpoint[0], viewpoint[1], viewpoint[2]],
            dropped_non_finite: 0,
        };
        let labels = match (keep, layout.label) {
            (Keep::All, Some(_)) => Some(Vec::with_capacity(capacity)),
            _ => None,
        };
        Builder {
            cloud,
            keep,
            labels,
        }
    }

    /// Adds one point read through `value` (floats) and `bits` (packed colour).
    fn push(
        &mut self,
        layout: &Layout,
        mut value: impl FnMut(Slot) -> Result<f32, PcdError>,
        bits: impl FnOnce(Slot) -> Result<u32, PcdError>,
    ) -> Result<(), PcdError> {
        let [x, y, z] = [
            value(layout.xyz[0])?,
            value(layout.xyz[1])?,
            value(layout.xyz[2])?,
        ];
        let finite = x.is_finite() && y.is_finite() && z.is_finite();
        if !finite {
            self.cloud.dropped_non_finite += 1;
            if self.keep == Keep::Finite {
                return Ok(());
            }
        }
        let [x, y, z] = if finite { [x, y, z] } else { [f32::NAN; 3] };
        if let (Some(slot), Some(labels)) = (layout.label, self.labels.as_mut()) {
            labels.push(value(slot)? as u32);
        }
        let point = match layout.rgb {
            Some(slot) => {
                let [b, g, r, _] = bits(slot)?.to_le_bytes();
                Point::xyz_rgb(x, y, z, r, g, b)
            }
            None => Point::xyz(x, y, z),
        };
        self.cloud.points.push(point);
        if let (Some(slots), Some(normals)) = (layout.normal, self.cloud.normals.as_mut()) {
            normals.push([value(slots[0])?, value(slots[1])?, value(slots[2])?]);
        }
        if let (Some(slot), Some(curvatures)) = (layout.curvature, self.cloud.curvatures.as_mut()) {
            curvatures.push(value(slot)?);
        }
        Ok(())
    }
}

/// Decodes the data section of `bytes` starting at `start`, keeping `keep`; returns the
/// cloud and, with [`Keep::All`], the `label` field if the file has one.
pub fn decode(
    header: &Header,
    bytes: &[u8],
    start: usize,
    keep: Keep,
) -> Result<(PointCloud, Option<Vec<u32>>), PcdError> {
    let data = bytes.get(start..).unwrap_or_default();
    let builder = match header.encoding {
        Encoding::Ascii => ascii(header, bytes, data, keep),
        Encoding::Binary => packed(header, data, false, keep),
        Encoding::BinaryCompressed => {
            let word = |i: usize| -> Result<usize, PcdError> {
                let b: [u8; 4] = data
                    .get(i..i + 4)
                    .and_then(|s| s.try_into().ok())
                    .ok_or_else(|| {
                        PcdError::CompressedSizes("the two size words are missing".into())
                    })?;
                Ok(u32::from_le_bytes(b) as usize)
            };
            let (compressed, raw) = (word(0)?, word(4)?);
            let expected = header.points.saturating_mul(header.point_size);
            if raw != expected {
                return Err(PcdError::CompressedSizes(format!(
                    "uncompressed size {raw} differs from {} points × {} bytes",
                    header.points, header.point_size
                )));
            }
            let stream = data
                .get(8..)
                .and_then(|d| d.get(..compressed))
                .ok_or_else(|| {
                    PcdError::CompressedSizes(format!(
                        "compressed size {compressed} exceeds the {} bytes present",
                        data.len().saturating_sub(8)
                    ))
                })?;
            if raw > compressed.saturating_mul(LZF_MAX_RATIO) {
                return Err(PcdError::CompressedSizes(format!(
                    "{compressed} compressed bytes cannot hold {raw} bytes"
                )));
            }
            let limit = crate::bounded_read::read_limit();
            if raw as u64 > limit {
                let error =
                    crate::bounded_read::too_large("the decompressed data", raw as u64, limit);
                return Err(PcdError::CompressedSizes(error.to_string()));
            }
            packed(
                header,
                &lzf::decompress(stream, raw).map_err(PcdError::Lzf)?,
                true,
                keep,
            )
        }
    }?;
    Ok((builder.cloud, builder.labels))
}

/// Binary records, point-major or (decompressed) field-major.
fn packed(
    header: &Header,
    data: &[u8],
    field_major: bool,
    keep: Keep,
) -> Result<Builder, PcdError> {
    let needed = header.points.checked_mul(header.point_size);
    if needed.is_none_or(|n| n > data.len()) {
        return Err(PcdError::Truncated {
            points: header.points,
            point_size: header.point_size,
            needed: needed.unwrap_or(usize::MAX),
            got: data.len(),
        });
    }
    let layout = Layout::new(header, field_major)?;
    let mut builder = Builder::new(&layout, header.points, header.viewpoint, keep);
    for i in 0..header.points {
        let at = |slot: Slot| {
            data.get(slot.start + i * slot.stride..)
                .and_then(|rest| rest.get(..slot.size))
                .ok_or(PcdError::Truncated {
                    points: header.points,
                    point_size: header.point_size,
                    needed: slot.start + i * slot.stride + slot.size,
                    got: data.len(),
                })
        };
        builder.push(
            &layout,
            |s| Ok(number(at(s)?, s.kind)),
            |s| Ok(word(at(s)?)),
        )?;
    }
    Ok(builder)
}

/// A packed little-endian value as f32.
fn number(b: &[u8], kind: Kind) -> f32 {
    let mut w = [0u8; 8];
    w.iter_mut().zip(b).for_each(|(d, s)| *d = *s);
    match (kind, b.len()) {
        (Kind::Float, 4) => f32::from_le_bytes([w[0], w[1], w[2], w[3]]),
        (Kind::Float, _) => f64::from_le_bytes(w) as f32,
        (Kind::Uint, _) => u64::from_le_bytes(w) as f32,
        (Kind::Int, n) => {
            let shift = 64 - 8 * n.clamp(1, 8) as u32;
            ((i64::from_le_bytes(w) << shift) >> shift) as f32
        }
    }
}

/// Four packed bytes as a colour word.
fn word(b: &[u8]) -> u32 {
    let mut w = [0u8; 4];
    w.iter_mut().zip(b).for_each(|(d, s)| *d = *s);
    u32::from_le_bytes(w)
}

/// One text line per point; blank lines are skipped.
fn ascii(header: &Header, whole: &[u8], data: &[u8], keep: Keep) -> Result<Builder, PcdError> {
    let layout = Layout::new(header, false)?;
    // Each value takes at least two bytes ("0 "), which bounds the reservation.
    let capacity = header.points.min(data.len() / (2 * header.values.max(1)));
    let mut builder = Builder::new(&layout, capacity, header.viewpoint, keep);
    let first_line = whole.len() - data.len();
    let first_line = whole
        .get(..first_line)
        .unwrap_or_default()
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1;
    let mut tokens: Vec<&str> = Vec::new();
    let mut lines = 0;
    for (n, raw) in data.split(|&b| b == b'\n').enumerate() {
        let line = first_line + n;
        let bad = |problem: String| PcdError::AsciiLine { line, problem };
        let text = std::str::from_utf8(raw).map_err(|_| bad("not text".into()))?;
        tokens.clear();
        tokens.extend(text.split_whitespace());
        if tokens.is_empty() {
            continue;
        }
        lines += 1;
        if lines > header.points {
            continue;
        }
        if tokens.len() < header.values {
            return Err(bad(format!(
                "{} values, {} expected",
                tokens.len(),
                header.values
            )));
        }
        let token = |slot: Slot| tokens.get(slot.column).copied().unwrap_or_default();
        let value = |slot: Slot| {
            let t = token(slot);
            match slot.kind {
                Kind::Float => t.parse::<f32>().ok(),
                Kind::Uint => t.parse::<u64>().ok().map(|v| v as f32),
                Kind::Int => t.parse::<i64>().ok().map(|v| v as f32),
            }
            .ok_or_else(|| {
                bad(format!(
                    "{} is not a {:?} number",
                    excerpt(t.as_bytes()),
                    slot.kind
                ))
            })
        };
        let bits = |slot: Slot| {
            let t = token(slot);
            match slot.kind {
                Kind::Float => t.parse::<f32>().ok().map(f32::to_bits),
                Kind::Uint => t.parse::<u32>().ok(),
                Kind::Int => t.parse::<i32>().ok().map(|v| v as u32),
            }
            .ok_or_else(|| bad(format!("{} is not a packed colour", excerpt(t.as_bytes()))))
        };
        builder.push(&layout, value, bits)?;
    }
    if lines != header.points {
        return Err(PcdError::PointCount {
            expected: header.points,
            got: lines,
        });
    }
    Ok(builder)
}
