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
    /// The format cannot hold what was asked.
    #[error("{}: {what}", path.display())]
    Unsupported {
        /// The file.
        path: PathBuf,
        /// What is not possible.
        what: String,
    },
    /// The file name ends in neither `.pcd` nor `.ply`.
    #[error("{}: unknown point-cloud format (expected a .pcd or .ply file)", path.display())]
    UnknownFormat {
        /// The file.
        path: PathBuf,
    },
}

/// The encoding of a written cloud: PCD has all three, PLY `ascii` and binary
/// (`binary_little_endian`).
pub use pcd::Encoding;

/// The point-cloud formats, chosen by a file's extension (case-insensitive).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// `.pcd`
    Pcd,
    /// `.ply`
    Ply,
}

impl Format {
    /// The format of `path` by its extension.
    pub fn of(path: &Path) -> Result<Format, IoError> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("pcd") => Ok(Format::Pcd),
            Some("ply") => Ok(Format::Ply),
            _ => Err(IoError::UnknownFormat { path: path.into() }),
        }
    }
}

/// The bytes of `cloud` in the format of `path`'s extension and `encoding` (PLY has no
/// compressed encoding: asking for one is an error naming the file).
pub fn cloud_bytes(
    path: &Path,
    cloud: &PointCloud,
    encoding: Encoding,
) -> Result<Vec<u8>, IoError> {
    match Format::of(path)? {
        Format::Pcd => pcd::to_bytes(cloud, encoding).map_err(|cause| IoError::Pcd {
            path: path.into(),
            cause,
        }),
        Format::Ply => {
            let ply_encoding = match encoding {
                Encoding::Ascii => ply::PlyEncoding::Ascii,
                Encoding::Binary => ply::PlyEncoding::BinaryLittleEndian,
                Encoding::BinaryCompressed => {
                    return Err(IoError::Unsupported {
                        path: path.into(),
                        what: "PLY has no compressed encoding (ascii or binary)".into(),
                    });
                }
            };
            ply::to_bytes(cloud, ply_encoding).map_err(|cause| IoError::Ply {
                path: path.into(),
                cause,
            })
        }
    }
}

/// Writes `cloud` to `path` in the format of its extension (`.pcd` or `.ply`) and `encoding`.
pub fn write_cloud(path: &Path, cloud: &PointCloud, encoding: Encoding) -> Result<(), IoError> {
    let bytes = cloud_bytes(path, cloud, encoding)?;
    std::fs::write(path, bytes).map_err(|cause| IoError::Os {
        path: path.into(),
        cause,
    })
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
    match Format::of(name)? {
        Format::Pcd => pcd::parse(bytes).map_err(|cause| IoError::Pcd {
            path: name.into(),
            cause,
        }),
        Format::Ply => ply::parse_cloud(bytes).map_err(|cause| IoError::Ply {
            path: name.into(),
            cause,
        }),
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

    /// A cloud with colours and normals, awkward floats included.
    fn sample(normals: bool) -> PointCloud {
        let points: Vec<Point> = (0..50)
            .map(|i| {
                let f = i as f32;
                Point::xyz_rgb(
                    f * 0.1234567,
                    -f / 3.0,
                    1e-7 * f + 0.8,
                    i as u8,
                    255 - i as u8,
                    7,
                )
            })
            .collect();
        let n = points.len();
        PointCloud {
            points,
            normals: normals.then(|| (0..n).map(|i| [i as f32 / 7.0, 0.5, -1.0 / 3.0]).collect()),
            ..PointCloud::default()
        }
    }

    #[test]
    fn pcd_to_ply_to_pcd_keeps_every_point_in_every_encoding() {
        for normals in [false, true] {
            let original = sample(normals);
            for pcd_encoding in [
                Encoding::Ascii,
                Encoding::Binary,
                Encoding::BinaryCompressed,
            ] {
                let pcd_bytes = cloud_bytes(Path::new("a.pcd"), &original, pcd_encoding).unwrap();
                let from_pcd = parse_cloud(Path::new("a.pcd"), &pcd_bytes).unwrap();
                for ply_encoding in [Encoding::Ascii, Encoding::Binary] {
                    let ply_bytes =
                        cloud_bytes(Path::new("b.PLY"), &from_pcd, ply_encoding).unwrap();
                    let from_ply = parse_cloud(Path::new("b.ply"), &ply_bytes).unwrap();
                    let back = cloud_bytes(Path::new("c.pcd"), &from_ply, pcd_encoding).unwrap();
                    let again = parse_cloud(Path::new("c.pcd"), &back).unwrap();
                    assert_eq!(
                        again.points, original.points,
                        "{pcd_encoding:?} {ply_encoding:?}"
                    );
                    assert_eq!(
                        again.normals, original.normals,
                        "{pcd_encoding:?} {ply_encoding:?}"
                    );
                }
            }
        }
        let ascii = cloud_bytes(Path::new("x.ply"), &sample(true), Encoding::Ascii).unwrap();
        assert!(ascii.starts_with(b"ply\nformat ascii 1.0\n"));
        let binary = cloud_bytes(Path::new("x.ply"), &sample(false), Encoding::Binary).unwrap();
        assert!(binary.starts_with(b"ply\nformat binary_little_endian 1.0\n"));
    }

    #[test]
    fn ply_refuses_compression_and_misaligned_normals() {
        let e = cloud_bytes(
            Path::new("x.ply"),
            &sample(false),
            Encoding::BinaryCompressed,
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.starts_with("x.ply: PLY has no compressed encoding"),
            "{e}"
        );
        let mut bad = sample(true);
        bad.normals.as_mut().unwrap().pop();
        let e = cloud_bytes(Path::new("x.ply"), &bad, Encoding::Ascii).unwrap_err();
        assert!(e.to_string().contains("49 normals for 50 points"), "{e}");
        assert!(write_cloud(Path::new("x.xyz"), &sample(false), Encoding::Ascii).is_err());
    }
}
