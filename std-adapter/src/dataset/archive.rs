//! Views inside `.tar.xz` archives, read by streaming the archive (no unpacking to disk):
//! tar has no index, so listing or fetching a member decodes the archive up to it.

use std::collections::HashMap;
use std::io::{BufReader, Read};
use std::path::Path;

use super::DatasetError;

/// True for a file name ending in `.tar.xz` or `.txz`.
pub fn is_archive(path: &Path) -> bool {
    let name = path
        .file_name()
        .and_then(|n| n.to_str())
        .unwrap_or_default();
    name.ends_with(".tar.xz") || name.ends_with(".txz")
}

/// Calls `visit(member, declared size, entry)` for every regular file in the archive, in archive order,
/// until it returns `Ok(false)`.
fn for_each(
    path: &Path,
    mut visit: impl FnMut(&str, u64, &mut dyn Read) -> std::io::Result<bool>,
) -> Result<(), DatasetError> {
    let err = |cause| DatasetError::Archive {
        path: path.into(),
        cause,
    };
    let file = crate::bounded_read::open_regular(path).map_err(err)?;
    let mut archive = tar::Archive::new(liblzma::read::XzDecoder::new(BufReader::new(file)));
    for entry in archive.entries().map_err(err)? {
        let mut entry = entry.map_err(err)?;
        if !entry.header().entry_type().is_file() {
            continue;
        }
        let member = entry
            .path()
            .map_err(err)?
            .to_string_lossy()
            .replace('\\', "/");
        let size = entry.size();
        if !visit(&member, size, &mut entry).map_err(err)? {
            break;
        }
    }
    Ok(())
}

/// A member's bytes: the size its tar header declares is checked against the global cap
/// ([`crate::bounded_read`]) before anything is decompressed, and the read stops there.
fn read_member(member: &str, size: u64, entry: &mut dyn Read) -> std::io::Result<Vec<u8>> {
    use crate::bounded_read::{Unsized, excerpt, read_bounded, read_limit, too_large};
    let what = format!("member {}", excerpt(member.as_bytes()));
    if size > read_limit() {
        return Err(too_large(&what, size, read_limit()));
    }
    read_bounded(Unsized(entry), &what, size)
}

/// The names of all regular files in the archive, in archive order.
pub fn list(path: &Path) -> Result<Vec<String>, DatasetError> {
    let mut names = Vec::new();
    for_each(path, |member, _, _| {
        names.push(member.to_string());
        Ok(true)
    })?;
    Ok(names)
}

/// The bytes of the `wanted` members (one pass over the archive); a missing member is an
/// error naming it.
pub fn read(path: &Path, wanted: &[&str]) -> Result<HashMap<String, Vec<u8>>, DatasetError> {
    let mut found = HashMap::with_capacity(wanted.len());
    for_each(path, |member, size, entry| {
        if wanted.contains(&member) {
            found.insert(member.to_string(), read_member(member, size, entry)?);
        }
        Ok(found.len() < wanted.len())
    })?;
    match wanted.iter().find(|m| !found.contains_key(**m)) {
        Some(missing) => Err(DatasetError::MissingMember {
            archive: path.into(),
            member: missing.to_string(),
        }),
        None => Ok(found),
    }
}
