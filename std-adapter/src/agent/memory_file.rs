//! Memory files on disk: the core's checksummed saved state ([`lense_core::learning::persist`]),
//! written atomically (temporary file in the same folder, fsync, rename, fsync of the
//! folder) so that a crash or a full disk never leaves a half-written memory file behind,
//! and read back with errors that name the file.

use lense_core::learning::persist::SavedState;
use std::path::{Path, PathBuf};

/// Why a memory file could not be read, rebuilt or written. Each message quotes its cause,
/// which is therefore not also chained as `source()`: the CLI's report states the problem
/// once.
#[derive(Debug, thiserror::Error)]
pub enum MemoryFileError {
    /// The file system refused.
    #[error("{path}: {cause}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        cause: std::io::Error,
    },
    /// The bytes are not a valid memory file (bad magic, version, truncation, checksum...).
    #[error("{path}: not a valid lense memory file: {cause}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        cause: lense_core::Error,
    },
    /// The file is valid but a member cannot be rebuilt as saved (unknown representation,
    /// another model than the one it was made with...).
    #[error("{path}: member {index} `{name}`: {cause}")]
    Member {
        /// The file.
        path: PathBuf,
        /// The member's position (0 = first).
        index: usize,
        /// The member's saved specification.
        name: String,
        /// Why it cannot be rebuilt.
        cause: Box<crate::representation::RepresentationError>,
    },
    /// A member cannot run on a device ([`super::device`]): a host-only representation, or
    /// parameters other than those the device describes with.
    #[error("{path}: member {index} `{name}` cannot run on the device: {reason}")]
    NotForDevice {
        /// The file.
        path: PathBuf,
        /// The member's position (0 = first).
        index: usize,
        /// The member's saved specification.
        name: String,
        /// Why.
        reason: String,
    },
    /// The agent refused an operation (capacity, dimensions, names).
    #[error("{path}: {cause}")]
    Agent {
        /// The file.
        path: PathBuf,
        /// The cause.
        cause: lense_core::Error,
    },
}

/// Reads `path` whole: a regular file, to the length its header declares
/// ([`crate::file_guard::read_memory`]: trailing bytes and special files refused).
pub fn read(path: &Path) -> Result<Vec<u8>, MemoryFileError> {
    crate::file_guard::read_memory(path).map_err(|cause| MemoryFileError::Io {
        path: path.to_owned(),
        cause,
    })
}

/// Reads `path` and verifies it is a complete, uncorrupted memory file.
pub fn read_verified(path: &Path) -> Result<Vec<u8>, MemoryFileError> {
    let bytes = read(path)?;
    SavedState::parse(&bytes).map_err(|cause| MemoryFileError::Invalid {
        path: path.to_owned(),
        cause,
    })?;
    Ok(bytes)
}

/// Replaces `path` by `bytes` atomically: readers see the old file or the new one, never a
/// mixture, and on any error the old file is untouched. Takes the file's lock (or reuses
/// this thread's) and replaces it safely ([`crate::file_guard`]).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), MemoryFileError> {
    use crate::file_guard::{DEFAULT_LOCK_TIMEOUT, MemoryFileLock};
    let replaced =
        MemoryFileLock::acquire(path, DEFAULT_LOCK_TIMEOUT).and_then(|l| l.replace(bytes));
    replaced.map_err(|cause| MemoryFileError::Io {
        path: path.to_owned(),
        cause,
    })
}

/// What a memory file holds, for people ([`summary_table`]) and scripts (its JSON).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct MemorySummary {
    /// How the members' answers are fused (`lense_core::Fusion` name).
    pub fusion: &'static str,
    /// Whether the agent teaches itself from confident answers.
    pub self_supervised: bool,
    /// The members (learners), in order.
    pub members: Vec<MemberSummary>,
    /// The categories, in label order, with their instance count in every member.
    pub categories: Vec<CategoryCounts>,
}

/// One member of a memory file.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct MemberSummary {
    /// Its short label (as `recognize` prints it and names it in a recognition).
    pub member: String,
    /// Its full representation specification.
    pub representation: String,
    /// Length of its feature vectors.
    pub dim: u32,
    /// k of its k-NN.
    pub k: usize,
    /// Its distance function.
    pub distance: &'static str,
    /// Its unknown threshold setting (`auto`, `midpoint`, `off` or a fixed distance).
    pub unknown: String,
    /// The threshold its calibration gives now, if it has one (spec: issue 11's
    /// leave-one-out calibration, `lense_core::Calibration::threshold`).
    pub calibrated_threshold: Option<f32>,
    /// Stored instances.
    pub instances: u32,
    /// How they are stored: `off` (full precision), `u16` or `u8`
    /// (`lense_core::learning::quantize`).
    pub quantization: &'static str,
    /// Bytes the stored instances take in the memory file (records, without labels).
    pub instance_bytes: u64,
}

/// One category of a memory file.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CategoryCounts {
    /// The category's name.
    pub name: String,
    /// Its stored instances, one count per member.
    pub instances: Vec<usize>,
}

impl MemorySummary {
    /// The summary of a memory not created yet: no members, no categories, the default
    /// settings.
    pub fn empty() -> Self {
        let config = lense_core::learning::agent::AgentConfig::default();
        MemorySummary {
            fusion: config.fusion.name(),
            self_supervised: config.self_supervised,
            members: Vec::new(),
            categories: Vec::new(),
        }
    }

    /// The summary of a parsed memory file.
    pub fn of(state: &SavedState<'_>) -> Self {
        let members: Vec<_> = state.members().collect();
        let labels = super::member_labels(members.iter().map(|m| m.header.name));
        let slots = state.label_slots();
        let counts: Vec<Vec<usize>> = members
            .iter()
            .map(|m| {
                let mut c = vec![0; slots];
                m.count_per_category(&mut c);
                c
            })
            .collect();
        let categories = state
            .labels()
            .enumerate()
            .filter_map(|(id, name)| {
                Some(CategoryCounts {
                    name: name?.to_owned(),
                    instances: counts
                        .iter()
                        .map(|c| c.get(id).copied().unwrap_or(0))
                        .collect(),
                })
            })
            .collect();
        let members = members
            .iter()
            .zip(labels)
            .map(|(m, member)| {
                let h = m.header;
                MemberSummary {
                    member,
                    representation: h.name.to_string(),
                    dim: h.dim,
                    k: h.knn.k,
                    distance: h.knn.distance.name(),
                    unknown: crate::representation::unknown_name(h.knn.unknown),
                    calibrated_threshold: m.calibration.and_then(|c| match h.knn.unknown {
                        lense_core::UnknownThreshold::Midpoint => c.midpoint(h.knn.distance),
                        _ => c.threshold(h.knn.distance),
                    }),
                    instances: h.instances,
                    quantization: h.quantization.name(),
                    instance_bytes: h
                        .quantization
                        .record_len(h.dim as usize)
                        .map_or(0, |r| r as u64 * u64::from(h.instances)),
                }
            })
            .collect();
        MemorySummary {
            fusion: state.config.fusion.name(),
            self_supervised: state.config.self_supervised,
            members,
            categories,
        }
    }
}

/// A readable table of a memory file: settings, then one row per category with its
/// instance count in every member (representation).
pub fn summary_table(state: &SavedState<'_>) -> String {
    use std::fmt::Write as _;
    let summary = MemorySummary::of(state);
    let mut out = String::new();
    let plural = |n: usize, one: &'static str, many: &'static str| if n == 1 { one } else { many };
    let (c, m) = (summary.categories.len(), summary.members.len());
    writeln!(
        out,
        "{c} {}, {m} {}, fusion: {}, self-supervised: {}",
        plural(c, "category", "categories"),
        plural(m, "member", "members"),
        summary.fusion,
        if summary.self_supervised { "yes" } else { "no" }
    )
    .ok();
    for member in &summary.members {
        let calibrated = member
            .calibrated_threshold
            .map_or("not yet".to_owned(), |t| format!("{t:.4}"));
        writeln!(
            out,
            "member {} = {}: dim {}, k {}, distance {}, unknown threshold {} \
             (calibrated: {calibrated}), {} instances, stored {} ({} bytes)",
            member.member,
            member.representation,
            member.dim,
            member.k,
            member.distance,
            member.unknown,
            member.instances,
            member.quantization,
            member.instance_bytes
        )
        .ok();
    }
    let width = summary
        .categories
        .iter()
        .map(|c| c.name.len())
        .max()
        .unwrap_or(8)
        .max(8);
    write!(out, "{:width$}", "category").ok();
    let widths: Vec<usize> = summary
        .members
        .iter()
        .map(|m| m.member.len().max(8))
        .collect();
    for (member, w) in summary.members.iter().zip(&widths) {
        write!(out, "  {:>w$}", member.member).ok();
    }
    out.push('\n');
    for category in &summary.categories {
        write!(out, "{:width$}", category.name).ok();
        for (count, w) in category.instances.iter().zip(&widths) {
            write!(out, "  {count:>w$}").ok();
        }
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::fs;

    #[test]
    fn atomic_write_replaces_and_leaves_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("agent.lense");
        write_atomic(&path, b"first").unwrap();
        write_atomic(&path, b"second").unwrap();
        assert_eq!(read(&path).unwrap(), b"second");
        let mut names: Vec<_> = fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        names.sort();
        assert_eq!(names, [".agent.lense.lock", "agent.lense"]);
    }

    #[test]
    fn failed_write_keeps_the_old_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("agent.lense");
        write_atomic(&path, b"old").unwrap();
        // The target is now a folder: rename fails, the temporary file must go.
        let blocked = dir.path().join("blocked");
        fs::create_dir_all(blocked.join("inner")).unwrap();
        assert!(write_atomic(&blocked, b"new").is_err());
        assert_eq!(read(&path).unwrap(), b"old");
        let temporaries = fs::read_dir(dir.path())
            .unwrap()
            .filter(|e| {
                e.as_ref()
                    .unwrap()
                    .file_name()
                    .to_string_lossy()
                    .contains("tmp")
            })
            .count();
        assert_eq!(temporaries, 0);
    }

    #[test]
    fn errors_name_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("garbage.lense");
        fs::write(&path, b"not an agent at all").unwrap();
        let err = read_verified(&path).unwrap_err().to_string();
        assert!(
            err.contains("garbage.lense") && err.contains("magic"),
            "{err}"
        );
        let missing = read_verified(&dir.path().join("missing.lense"))
            .unwrap_err()
            .to_string();
        assert!(missing.contains("missing.lense"), "{missing}");
    }
}
