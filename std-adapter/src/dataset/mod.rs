//! Object-view datasets: a deterministic list of (category, instance, view) found in a
//! folder of view files or of `.tar.xz` archives, with clouds loaded lazily and in parallel.
//!
//! [`Dataset::open`] only lists the views (for archives that means one decoding pass per
//! archive, in parallel); [`Dataset::load`] reads one view and [`Dataset::load_all`] reads
//! them all, decoding each archive once. Views are ordered by category, instance, then the
//! numbers in the file name (`bowl_2` before `bowl_10`).

mod archive;
mod layout;
mod summary;

#[cfg(test)]
mod tests;

use std::collections::BTreeMap;
use std::fmt;
use std::path::{Path, PathBuf};

use rayon::prelude::*;
use thiserror::Error;

pub use layout::Layout;
pub use summary::{CategorySummary, Spread, Summary};

use crate::io::{self, IoError, PointCloud};

/// Deepest folder nesting searched below the root (Washington views sit at depth 3).
const MAX_DEPTH: usize = 3;

/// Where a view's bytes are.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum ViewSource {
    /// A `.pcd` or `.ply` file.
    File(PathBuf),
    /// A member of a `.tar.xz` archive.
    Archive {
        /// The archive file.
        archive: PathBuf,
        /// The member's path inside it.
        member: String,
    },
}

impl fmt::Display for ViewSource {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ViewSource::File(path) => write!(f, "{}", path.display()),
            ViewSource::Archive { archive, member } => write!(f, "{}:{member}", archive.display()),
        }
    }
}

/// One view of a dataset.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct ViewRef {
    /// Category name as the layout gives it.
    pub category: String,
    /// Object instance, where the layout records it (Washington).
    pub instance: Option<String>,
    /// Where the view's bytes are.
    pub source: ViewSource,
}

/// A dataset could not be listed or a view could not be loaded; each names the path.
#[derive(Debug, Error)]
pub enum DatasetError {
    /// A folder or file could not be read.
    #[error("{}: {cause}", path.display())]
    Os {
        /// The path.
        path: PathBuf,
        /// What the OS said.
        cause: std::io::Error,
    },
    /// An archive is not a readable `.tar.xz`.
    #[error("{}: not a readable .tar.xz archive: {cause}", path.display())]
    Archive {
        /// The archive.
        path: PathBuf,
        /// What the decoder said.
        cause: std::io::Error,
    },
    /// A listed member has gone from its archive.
    #[error("{}: no member {member:?}", archive.display())]
    MissingMember {
        /// The archive.
        archive: PathBuf,
        /// The member.
        member: String,
    },
    /// No file under the path follows the layout.
    #[error("{}: no views in the {layout} layout found", path.display())]
    NoViews {
        /// The dataset path.
        path: PathBuf,
        /// The layout asked for.
        layout: Layout,
    },
    /// A view file is not a valid point cloud.
    #[error(transparent)]
    Cloud(#[from] IoError),
}

/// A listed dataset.
#[derive(Debug, Clone)]
pub struct Dataset {
    root: PathBuf,
    layout: Layout,
    archives: usize,
    ignored: usize,
    views: Vec<ViewRef>,
    categories: Vec<String>,
}

impl Dataset {
    /// Lists the views under `path`: a folder of view files, a folder of `.tar.xz` archives,
    /// or one archive. `Layout::Auto` picks the layout that matches the most files.
    pub fn open(path: &Path, layout: Layout) -> Result<Dataset, DatasetError> {
        let os = |cause| DatasetError::Os {
            path: path.into(),
            cause,
        };
        let meta = std::fs::metadata(path).map_err(os)?;
        let archives: Vec<PathBuf> = if meta.is_file() && archive::is_archive(path) {
            vec![path.to_path_buf()]
        } else if meta.is_dir() {
            let mut found = Vec::new();
            for entry in std::fs::read_dir(path).map_err(os)? {
                let entry_path = entry.map_err(os)?.path();
                if entry_path.is_file() && archive::is_archive(&entry_path) {
                    found.push(entry_path);
                }
            }
            found.sort();
            found
        } else {
            Vec::new()
        };
        // Every candidate file as (path relative to its container, source).
        let candidates: Vec<(String, ViewSource)> = if archives.is_empty() {
            let mut files = Vec::new();
            walk(path, "", 0, &mut files)?;
            files
                .into_iter()
                .map(|(rel, file)| (rel, ViewSource::File(file)))
                .collect()
        } else {
            let listed: Vec<Vec<String>> = archives
                .par_iter()
                .map(|a| archive::list(a))
                .collect::<Result<_, _>>()?;
            let pairs = archives.iter().zip(listed);
            pairs
                .flat_map(|(a, members)| {
                    members.into_iter().map(|m| {
                        (
                            m.clone(),
                            ViewSource::Archive {
                                archive: a.clone(),
                                member: m,
                            },
                        )
                    })
                })
                .collect()
        };
        let count = |l: Layout| {
            candidates
                .iter()
                .filter(|(rel, _)| layout::classify(l, rel).is_some())
                .count()
        };
        let chosen = match layout {
            Layout::Auto => {
                let best = Layout::CONCRETE.into_iter().map(|l| (count(l), l));
                // max_by_key keeps the last maximum; reverse so the first of CONCRETE wins ties.
                best.rev()
                    .max_by_key(|(n, _)| *n)
                    .map_or(Layout::CategoryFolders, |(_, l)| l)
            }
            concrete => concrete,
        };
        let cloud_files = candidates
            .iter()
            .filter(|(rel, _)| layout::is_cloud_file(rel))
            .count();
        let mut labelled: Vec<(layout::Labels, String, ViewSource)> = candidates
            .into_iter()
            .filter_map(|(rel, source)| Some((layout::classify(chosen, &rel)?, rel, source)))
            .collect();
        if labelled.is_empty() {
            return Err(DatasetError::NoViews {
                path: path.into(),
                layout,
            });
        }
        labelled.sort_by(|a, b| {
            let key = |(l, rel, s): &(layout::Labels, String, ViewSource)| {
                (
                    l.category.clone(),
                    l.instance.clone(),
                    l.numbers.clone(),
                    rel.clone(),
                    s.to_string(),
                )
            };
            key(a).cmp(&key(b))
        });
        let views: Vec<ViewRef> = labelled
            .into_iter()
            .map(|(l, _, source)| ViewRef {
                category: l.category,
                instance: l.instance,
                source,
            })
            .collect();
        let mut categories: Vec<String> = views.iter().map(|v| v.category.clone()).collect();
        categories.dedup();
        Ok(Dataset {
            root: path.into(),
            layout: chosen,
            archives: archives.len(),
            ignored: cloud_files.saturating_sub(views.len()),
            views,
            categories,
        })
    }

    /// The path the dataset was opened from.
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// The layout in use (detected, or the one asked for).
    pub fn layout(&self) -> Layout {
        self.layout
    }

    /// How many `.tar.xz` archives hold the views (0 for plain files).
    pub fn archives(&self) -> usize {
        self.archives
    }

    /// `.pcd`/`.ply` files found that do not follow the layout (so are not views).
    pub fn ignored(&self) -> usize {
        self.ignored
    }

    /// The views, in the dataset's deterministic order.
    pub fn views(&self) -> &[ViewRef] {
        &self.views
    }

    /// The category names, sorted.
    pub fn categories(&self) -> &[String] {
        &self.categories
    }

    /// The bytes of one view's file (for an archive member, decodes the archive up to it).
    pub fn read_bytes(&self, view: &ViewRef) -> Result<Vec<u8>, DatasetError> {
        match &view.source {
            ViewSource::File(path) => {
                crate::bounded_read::read_file(path, u64::MAX).map_err(|cause| DatasetError::Os {
                    path: path.clone(),
                    cause,
                })
            }
            ViewSource::Archive {
                archive: path,
                member,
            } => {
                let mut bytes = archive::read(path, &[member.as_str()])?;
                Ok(bytes.remove(member).unwrap_or_default())
            }
        }
    }

    /// Reads one view.
    pub fn load(&self, view: &ViewRef) -> Result<PointCloud, DatasetError> {
        parse(view, &self.read_bytes(view)?)
    }

    /// The bytes of every view, in [`Dataset::views`] order, read in parallel with each
    /// archive decoded once.
    pub fn read_all_bytes(&self) -> Result<Vec<Vec<u8>>, DatasetError> {
        // Views grouped by archive; plain files each read on their own.
        let mut by_archive: BTreeMap<&Path, Vec<usize>> = BTreeMap::new();
        for (i, view) in self.views.iter().enumerate() {
            if let ViewSource::Archive { archive, .. } = &view.source {
                by_archive.entry(archive.as_path()).or_default().push(i);
            }
        }
        let archives: Vec<(&Path, Vec<usize>)> = by_archive.into_iter().collect();
        let decoded = archives
            .par_iter()
            .map(|(path, indices)| {
                let members: Vec<&str> = indices
                    .iter()
                    .filter_map(|&i| member_of(self.views.get(i)?))
                    .collect();
                archive::read(path, &members)
            })
            .collect::<Result<Vec<_>, _>>()?;
        let mut found: Vec<Option<Vec<u8>>> = vec![None; self.views.len()];
        for ((_, indices), mut members) in archives.iter().zip(decoded) {
            for &i in indices {
                if let (Some(slot), Some(name)) =
                    (found.get_mut(i), self.views.get(i).and_then(member_of))
                {
                    *slot = members.remove(name);
                }
            }
        }
        let bytes: Vec<Result<Vec<u8>, DatasetError>> = self
            .views
            .par_iter()
            .zip(found)
            .map(|(view, bytes)| match bytes {
                Some(bytes) => Ok(bytes),
                None => self.read_bytes(view),
            })
            .collect();
        bytes.into_iter().collect()
    }

    /// Reads every view in parallel, in [`Dataset::views`] order, decoding each archive once;
    /// fails with the first failing view's error.
    pub fn load_all(&self) -> Result<Vec<PointCloud>, DatasetError> {
        let bytes = self.read_all_bytes()?;
        let clouds: Vec<Result<PointCloud, DatasetError>> = self
            .views
            .par_iter()
            .zip(bytes.par_iter())
            .map(|(view, data)| parse(view, data))
            .collect();
        clouds.into_iter().collect()
    }
}

/// The member name of an archived view.
fn member_of(view: &ViewRef) -> Option<&str> {
    match &view.source {
        ViewSource::Archive { member, .. } => Some(member),
        ViewSource::File(_) => None,
    }
}

/// Parses a view's bytes, naming the view's source in errors.
fn parse(view: &ViewRef, data: &[u8]) -> Result<PointCloud, DatasetError> {
    Ok(io::parse_cloud(Path::new(&view.source.to_string()), data)?)
}

/// Collects `.pcd`/`.ply` files below `dir` as (`/`-joined relative path, full path).
fn walk(
    dir: &Path,
    prefix: &str,
    depth: usize,
    out: &mut Vec<(String, PathBuf)>,
) -> Result<(), DatasetError> {
    let os = |cause| DatasetError::Os {
        path: dir.into(),
        cause,
    };
    for entry in std::fs::read_dir(dir).map_err(os)? {
        let entry = entry.map_err(os)?;
        let path = entry.path();
        let name = entry.file_name().to_string_lossy().into_owned();
        let rel = if prefix.is_empty() {
            name
        } else {
            format!("{prefix}/{name}")
        };
        // Symbolic links are followed (datasets are often assembled from links to category
        // folders or views); the depth limit stops link cycles. A dangling link is named.
        let mut kind = entry.file_type().map_err(os)?;
        if kind.is_symlink() {
            kind = std::fs::metadata(&path)
                .map_err(|cause| DatasetError::Os {
                    path: path.clone(),
                    cause,
                })?
                .file_type();
        }
        if kind.is_dir() && depth < MAX_DEPTH {
            walk(&path, &rel, depth + 1, out)?;
        } else if kind.is_file() {
            out.push((rel, path));
        }
    }
    Ok(())
}
