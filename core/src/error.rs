//! The one error type of the core. Every variant says which input or limit was wrong.

use core::fmt;

/// Everything that can go wrong in the core. No function of the core panics; each failure
/// is one of these.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Error {
    /// The cloud has no points (after filtering, where a function filters).
    EmptyCloud,
    /// The cloud has too few points for the computation: `needed` at least, `got` given.
    TooFewPoints {
        /// Minimum number of points the computation needs.
        needed: usize,
        /// Number of points it was given.
        got: usize,
    },
    /// A point has a NaN or infinite coordinate, at this index of the cloud.
    NonFinitePoint {
        /// Index of the first offending point.
        index: usize,
    },
    /// All points are identical, collinear or coplanar where the computation needs volume
    /// or area (for example ESF could never draw a valid triangle).
    DegenerateCloud,
    /// A caller-provided buffer is too small: `needed` elements, `got` given.
    BufferTooSmall {
        /// Elements the buffer must hold.
        needed: usize,
        /// Elements the buffer holds.
        got: usize,
    },
    /// A vector has the wrong dimension: `expected`, `got`.
    DimensionMismatch {
        /// Dimension the memory or function works with.
        expected: usize,
        /// Dimension it was given.
        got: usize,
    },
    /// A fixed-capacity container is full; nothing was changed.
    CapacityExceeded {
        /// The container's capacity.
        capacity: usize,
    },
    /// A parameter is out of its valid range; the string names it.
    InvalidParameter(&'static str),
    /// No category has this id (never taught, or forgotten).
    UnknownCategory,
    /// A category name is longer than the name table's fixed string capacity, or empty.
    InvalidName,
    /// A category with this name exists already.
    DuplicateName,
    /// A saved state does not start with lense's magic bytes.
    BadMagic,
    /// A saved state was written by an unsupported format version.
    UnsupportedVersion {
        /// The version found in the header.
        found: u16,
    },
    /// A saved state ends before its header says it should.
    Truncated {
        /// Bytes the header announces (header included).
        needed: usize,
        /// Bytes available.
        got: usize,
    },
    /// A saved state's checksum does not match its body: the bytes were corrupted.
    ChecksumMismatch,
    /// A saved state passed its checksum but its body does not decode, or does not fit the
    /// agent it is loaded into (different representations, dimensions or capacities).
    Malformed(&'static str),
    /// An intermediate value became NaN or infinite (for example a covariance of coordinates so
    /// large that their squares overflow f32); the string names the quantity.
    NonFiniteValue(&'static str),
    /// An iterative numerical method did not converge; the string names it.
    NoConvergence(&'static str),
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::EmptyCloud => write!(f, "the point cloud is empty"),
            Error::TooFewPoints { needed, got } => {
                write!(
                    f,
                    "the point cloud has {got} points, at least {needed} are needed"
                )
            }
            Error::NonFinitePoint { index } => {
                write!(f, "point {index} has a NaN or infinite coordinate")
            }
            Error::DegenerateCloud => {
                write!(
                    f,
                    "the point cloud is degenerate (identical, collinear or flat points)"
                )
            }
            Error::BufferTooSmall { needed, got } => {
                write!(f, "buffer too small: {needed} elements needed, {got} given")
            }
            Error::DimensionMismatch { expected, got } => {
                write!(
                    f,
                    "vector dimension {got} does not match the expected {expected}"
                )
            }
            Error::CapacityExceeded { capacity } => {
                write!(f, "capacity of {capacity} exceeded; nothing was changed")
            }
            Error::InvalidParameter(what) => write!(f, "invalid parameter: {what}"),
            Error::UnknownCategory => write!(f, "no such category"),
            Error::InvalidName => write!(f, "category name is empty or too long"),
            Error::DuplicateName => write!(f, "a category with this name exists already"),
            Error::BadMagic => write!(f, "not a lense agent state (bad magic bytes)"),
            Error::UnsupportedVersion { found } => {
                write!(f, "unsupported agent state format version {found}")
            }
            Error::Truncated { needed, got } => {
                write!(
                    f,
                    "agent state truncated: {needed} bytes expected, {got} present"
                )
            }
            Error::ChecksumMismatch => write!(f, "agent state corrupted (checksum mismatch)"),
            Error::Malformed(what) => write!(f, "agent state malformed: {what}"),
            Error::NonFiniteValue(what) => write!(f, "{what} is not finite"),
            Error::NoConvergence(what) => write!(f, "{what} did not converge"),
        }
    }
}

impl core::error::Error for Error {}
