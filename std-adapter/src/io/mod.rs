//! Point clouds in and out: PCD ([`pcd`]) and PLY ([`ply`]) files, read into one
//! [`PointCloud`] whatever the file's field layout.
//!
//! Every error names the file and what is wrong with it ([`IoError`]); no reader panics or
//! allocates more than the file's own size justifies, whatever its header claims.

pub mod lzf;
pub mod pcd;
pub mod ply;

use std::path::{Path, PathBuf};

use lense_core::{Cloud, Point};
use thiserror::Error;

/// A point cloud as read from a file, with the optional per-point attributes lense uses.
///
/// Points with a non-finite coordinate (NaN pixels of organised clouds) are dropped on
/// reading and counted in `dropped_non_finite`; `normals` and `curvatures`, when present,
/// stay aligned with `points`. Files without colour give grey points ([`Point::xyz`]).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PointCloud {
    /// The finite points, in file order.
    pub points: Vec<Point>,
    /// Per-point normals (`normal_x/y/z`), if the file has them; may hold NaN.
    pub normals: Option<Vec<[f32; 3]>>,
    /// Per-point curvature, if the file has it.
    pub curvatures: Option<Vec<f32>>,
    /// Sensor origin (PCD `VIEWPOINT` translation; origin otherwise), used to orient
    /// normals and by VFH's viewpoint component.
    pub viewpoint: [f32; 3],
    /// How many points of the file were dropped for a non-finite coordinate.
    pub dropped_non_finite: usize,
}

impl PointCloud {
    /// A cloud of `points` with no normals or curvature, viewpoint at the origin.
    pub fn from_points(points: Vec<Point>) -> Self {
        PointCloud {
            points,
            ..PointCloud::default()
        }
    }

    /// The points as a core [`Cloud`] (fails only when there are none).
    pub fn cloud(&self) -> Result<Cloud<'_>, lense_core::Error> {
        Cloud::new(&self.points)
    }
}

/// A point-cloud file could not be read or written; each variant names the file.
///
/// The message quotes the cause, which is therefore not also chained as `source()`: an
/// `anyhow` report (`{:#}`, as the CLI prints) states the problem once.
#[derive(Debug, Error)]
pub enum IoError {
    /// The operating system refused to read or write the file.
    #[error("{}: {cause}", path.display())]
    Os {
        /// The file.
        path: PathBuf,
        /// What the OS said.
        cause: std::io::Error,
    },
    /// The file is not a valid PCD file.
    #[error("{}: {cause}", path.display())]
    Pcd {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        cause: pcd::PcdError,
    },
    /// The file is not a valid PLY file.
    #[error("{}: {cause}", path.display())]
    Ply {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        cause: ply::PlyError,
    },
    /// The file name ends in neither `.pcd` nor `.ply`.
    #[error("{}: unknown point-cloud format (expected a .pcd or .ply file)", path.display())]
    UnknownFormat {
        /// The file.
        path: PathBuf,
    },
}

/// Reads a `.pcd` or `.ply` file (by extension, case-insensitive).
pub fn read_cloud(path: &Path) -> Result<PointCloud, IoError> {
    let bytes = crate::bounded_read::read_file(path, u64::MAX).map_err(|cause| IoError::Os {
        path: path.into(),
        cause,
    })?;
    parse_cloud(path, &bytes)
}

/// Parses the bytes of a point-cloud file named `name` (the name chooses the format and is
/// quoted in errors; it need not exist on disk, e.g. a member of an archive).
pub fn parse_cloud(name: &Path, bytes: &[u8]) -> Result<PointCloud, IoError> {
    let ext = name
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("pcd") => pcd::parse(bytes).map_err(|cause| IoError::Pcd {
            path: name.into(),
            cause,
        }),
        Some("ply") => ply::parse_cloud(bytes).map_err(|cause| IoError::Ply {
            path: name.into(),
            cause,
        }),
        _ => Err(IoError::UnknownFormat { path: name.into() }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dispatches_on_extension_and_names_the_file() {
        let bytes = pcd::to_bytes(
            &PointCloud::from_points(vec![Point::xyz(1.0, 2.0, 3.0)]),
            pcd::Encoding::Ascii,
        )
        .unwrap();
        let cloud = parse_cloud(Path::new("a/b.PCD"), &bytes).unwrap();
        assert_eq!(cloud.points, vec![Point::xyz(1.0, 2.0, 3.0)]);
        let err = parse_cloud(Path::new("a/b.xyz"), &bytes).unwrap_err();
        assert!(
            err.to_string()
                .starts_with("a/b.xyz: unknown point-cloud format"),
            "{err}"
        );
        let err = parse_cloud(Path::new("a/c.ply"), &bytes).unwrap_err();
        assert!(
            err.to_string().starts_with("a/c.ply: PLY header line 1"),
            "{err}"
        );
        let err = read_cloud(Path::new("/nonexistent/x.pcd")).unwrap_err();
        assert!(err.to_string().starts_with("/nonexistent/x.pcd: "), "{err}");
    }
}
