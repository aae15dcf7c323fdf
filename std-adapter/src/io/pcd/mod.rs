//! PCD files (PCL's Point Cloud Data format, header versions 0.5–0.7) in all three
//! encodings: `ascii`, `binary` and `binary_compressed` (LZF, field-major).
//!
//! Own parser rather than pcd-rs: lense needs to parse bytes that are not files (members of
//! `.tar.xz` datasets), to count and drop NaN points of organised clouds, to accept colour as
//! float-packed `rgb`, integer `rgb` or `rgba`, and to bound every allocation by the input's
//! size whatever the header claims; pcd-rs reads records into per-field enums through a
//! `Read` stream and leaves those to the caller. pcd-rs stays the comparison peer in the
//! loading benchmark.
//!
//! Reading keeps `x y z` (required), colour (`rgb` or `rgba`, 4 bytes each), `normal_x/y/z`
//! and `curvature`; any other field (any SIZE/TYPE/COUNT) is skipped. Writing produces
//! `x y z rgb [normal_x normal_y normal_z] [curvature]`, all `F 4`, colour float-packed as
//! PCL's `PointXYZRGB` does.

mod decode;
mod header;
mod write;

#[cfg(test)]
mod tests;

use std::path::Path;

use thiserror::Error;

use super::lzf::LzfError;
use super::{IoError, PointCloud};

pub use write::to_bytes;

/// The three PCD data encodings.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Encoding {
    /// One text line per point.
    Ascii,
    /// Packed little-endian records, point-major.
    Binary,
    /// LZF-compressed, field-major (all x, then all y, ...).
    BinaryCompressed,
}

/// What is wrong with PCD bytes.
#[derive(Debug, Error)]
pub enum PcdError {
    /// A header line is malformed, or the header lines disagree.
    #[error("PCD header line {line}: {problem}")]
    Header {
        /// 1-based line number.
        line: usize,
        /// The problem.
        problem: String,
    },
    /// A field lense reads has a layout it cannot read (e.g. a 2-byte `rgb`).
    #[error("PCD field {}: {problem}", crate::bounded_read::excerpt(.field.as_bytes()))]
    Field {
        /// The field name.
        field: String,
        /// The problem.
        problem: String,
    },
    /// Binary data is shorter than the header announces.
    #[error(
        "PCD data truncated: {points} points × {point_size} bytes need {needed} bytes, {got} present"
    )]
    Truncated {
        /// Points announced.
        points: usize,
        /// Bytes per point.
        point_size: usize,
        /// Bytes needed.
        needed: usize,
        /// Bytes present.
        got: usize,
    },
    /// An ASCII data line cannot be read.
    #[error("PCD data line {line}: {problem}")]
    AsciiLine {
        /// 1-based line number within the file.
        line: usize,
        /// The problem.
        problem: String,
    },
    /// The number of ASCII data lines differs from the header's point count.
    #[error("PCD header announces {expected} points, the ASCII data has {got} lines")]
    PointCount {
        /// Points announced.
        expected: usize,
        /// Lines found.
        got: usize,
    },
    /// The sizes before `binary_compressed` data are impossible for this header or file.
    #[error("PCD compressed data: {0}")]
    CompressedSizes(String),
    /// The LZF stream is corrupt (quoted in the message, not chained as a source).
    #[error("PCD compressed data: {0}")]
    Lzf(LzfError),
    /// The cloud to write has attribute vectors of another length than its points.
    #[error("cannot write PCD: {what} has {len} entries for {points} points")]
    Misaligned {
        /// `normals` or `curvatures`.
        what: &'static str,
        /// Entries in it.
        len: usize,
        /// Points in the cloud.
        points: usize,
    },
}

/// Parses the bytes of a PCD file (its finite points).
pub fn parse(bytes: &[u8]) -> Result<PointCloud, PcdError> {
    let (header, data_start) = header::parse(bytes)?;
    Ok(decode::decode(&header, bytes, data_start, decode::Keep::Finite)?.0)
}

/// A whole PCD file, every point kept in file order (a frame for segmentation).
#[derive(Debug, Clone, PartialEq)]
pub struct RawFrame {
    /// Every point of the file, in file order; non-finite ones have NaN coordinates (their
    /// colour kept). `dropped_non_finite` counts them.
    pub cloud: PointCloud,
    /// `WIDTH`.
    pub width: usize,
    /// `HEIGHT` (1 for an unorganised cloud).
    pub height: usize,
    /// The `label` field (any integer or float type), one per point, if the file has one.
    pub labels: Option<Vec<u32>>,
}

/// Parses the bytes of a PCD file keeping every point and the `label` field.
pub fn parse_frame(bytes: &[u8]) -> Result<RawFrame, PcdError> {
    let (header, data_start) = header::parse(bytes)?;
    let (cloud, labels) = decode::decode(&header, bytes, data_start, decode::Keep::All)?;
    Ok(RawFrame {
        cloud,
        width: header.width,
        height: header.height,
        labels,
    })
}

/// Reads a PCD file.
pub fn read(path: &Path) -> Result<PointCloud, IoError> {
    let bytes = crate::bounded_read::read_file(path, u64::MAX).map_err(|cause| IoError::Os {
        path: path.into(),
        cause,
    })?;
    parse(&bytes).map_err(|cause| IoError::Pcd {
        path: path.into(),
        cause,
    })
}

/// Writes `cloud` to a PCD file in `encoding`.
pub fn write(path: &Path, cloud: &PointCloud, encoding: Encoding) -> Result<(), IoError> {
    let bytes = to_bytes(cloud, encoding).map_err(|cause| IoError::Pcd {
        path: path.into(),
        cause,
    })?;
    std::fs::write(path, bytes).map_err(|cause| IoError::Os {
        path: path.into(),
        cause,
    })
}
