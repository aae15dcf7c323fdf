//! On-disk embedding cache: the per-image embeddings of an object's views, keyed by the
//! model file's sha256, every setting that changes the images or their preprocessing, and
//! the cloud's content, so an evaluation never embeds the same view twice.
//!
//! One file per key, `<dir>/<sha256 hex>.f32`, little-endian f32 values. Files are written
//! to a temporary name unique to the writer (host name, process id and a count, so also
//! across the nodes of a cluster sharing the folder) and renamed, so concurrent writers never leave a
//! partial entry; an entry of the wrong length counts as a miss and is overwritten. The
//! evaluations' feature cache ([`crate::eval::features`]) uses the same store.

use super::DeepError;

use lense_core::Cloud;
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};

/// A folder of cached embeddings.
#[derive(Debug, Clone)]
pub struct EmbeddingCache {
    dir: PathBuf,
}

/// The cache key of one object under one model and set of settings.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CacheKey(String);

impl CacheKey {
    /// Key of `cloud` for the model with file hash `model_sha256` and `settings` (any text
    /// that changes whenever the views or the preprocessing change).
    pub fn new(model_sha256: &str, settings: &str, cloud: &Cloud<'_>) -> Self {
        let mut h = Sha256::new();
        for part in [model_sha256.as_bytes(), settings.as_bytes()] {
            h.update((part.len() as u64).to_le_bytes());
            h.update(part);
        }
        h.update((cloud.len() as u64).to_le_bytes());
        for p in cloud.points() {
            for v in p.position() {
                h.update(v.to_bits().to_le_bytes());
            }
            h.update([p.r, p.g, p.b]);
        }
        CacheKey(hex(&h.finalize()))
    }
}

impl EmbeddingCache {
    /// Opens (creating it if needed) the cache folder `dir`.
    pub fn open(dir: &Path) -> Result<Self, DeepError> {
        std::fs::create_dir_all(dir).map_err(|source| DeepError::Io {
            path: dir.to_path_buf(),
            error: source,
        })?;
        Ok(EmbeddingCache {
            dir: dir.to_path_buf(),
        })
    }

    fn file(&self, key: &CacheKey) -> PathBuf {
        self.dir.join(format!("{}.f32", key.0))
    }

    /// The cached values of `key` if an entry of exactly `len` values exists.
    pub fn get(&self, key: &CacheKey, len: usize) -> Result<Option<Vec<f32>>, DeepError> {
        let path = self.file(key);
        let bytes = match std::fs::read(&path) {
            Ok(b) => b,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(source) => {
                return Err(DeepError::Io {
                    path,
                    error: source,
                });
            }
        };
        if bytes.len() != len * 4 {
            return Ok(None);
        }
        let values = bytes
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]));
        Ok(Some(values.collect()))
    }

    /// Stores `values` under `key`.
    pub fn put(&self, key: &CacheKey, values: &[f32]) -> Result<(), DeepError> {
        let path = self.file(key);
        let tmp = self.dir.join(format!(".{}.{}.tmp", key.0, writer_id()));
        let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
        std::fs::write(&tmp, bytes)
            .and_then(|()| std::fs::rename(&tmp, &path))
            .map_err(|source| DeepError::Io {
                path,
                error: source,
            })
    }
}

/// A name no other writer uses at the same time, also on the other nodes of a cluster
/// sharing the folder: host name, process id, and a count within the process.
fn writer_id() -> String {
    static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let host = std::fs::read_to_string("/proc/sys/kernel/hostname")
        .or_else(|_| std::env::var("HOSTNAME"))
        .unwrap_or_default();
    let host: String = host
        .trim()
        .chars()
        .filter(|c| c.is_ascii_alphanumeric() || *c == '-')
        .collect();
    let n = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    format!("{host}.{}.{n}", std::process::id())
}

/// Lowercase hex of `bytes`.
pub(crate) fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use lense_core::Point;

    #[test]
    fn keys_depend_on_model_settings_and_cloud_content() {
        let a = [Point::xyz(0.0, 0.0, 0.0), Point::xyz(1.0, 0.0, 0.0)];
        let mut b = a;
        b[1].r = 7;
        let (ca, cb) = (Cloud::new(&a).unwrap(), Cloud::new(&b).unwrap());
        let k = CacheKey::new("m", "s", &ca);
        assert_eq!(k, CacheKey::new("m", "s", &ca));
        assert_ne!(k, CacheKey::new("m2", "s", &ca));
        assert_ne!(k, CacheKey::new("m", "s2", &ca));
        assert_ne!(k, CacheKey::new("m", "s", &cb));
        // Length prefixes keep ("ab", "c") and ("a", "bc") apart.
        assert_ne!(CacheKey::new("ab", "c", &ca), CacheKey::new("a", "bc", &ca));
    }

    #[test]
    fn round_trips_and_treats_wrong_lengths_as_misses() {
        let dir = tempfile::tempdir().unwrap();
        let cache = EmbeddingCache::open(&dir.path().join("sub")).unwrap();
        let pts = [Point::xyz(0.0, 0.0, 0.0)];
        let key = CacheKey::new("m", "s", &Cloud::new(&pts).unwrap());
        assert_eq!(cache.get(&key, 3).unwrap(), None);
        cache.put(&key, &[1.0, -2.5, 3.25]).unwrap();
        assert_eq!(cache.get(&key, 3).unwrap(), Some(vec![1.0, -2.5, 3.25]));
        assert_eq!(cache.get(&key, 4).unwrap(), None);
    }
}
