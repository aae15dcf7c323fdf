//! Views inside `.tar.xz` archives, read by streaming the archive (no unpacking to disk):
//! tar has no index, so listing or fetching a member decodes the archive up to it.

use std::collections::HashMap;
use std::fs::File;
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

/// Calls `visit(member, entry)` for every regular file in the archive, in archive order,
/// until it returns `Ok(false)`.
fn for_each(
    path: &Path,
    mut visit: impl FnMut(&str, &mut dyn Read) -> std::io::Result<bool>,
) -> Result<(), DatasetError> {
    let err = |cause| DatasetError::Archive {
        path: path.into(),
        cause,
    };
    let file = File::open(path).map_err(err)?;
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
        if !visit(&member, &mut entry).map_err(err)? {
            break;
        }
    }
    Ok(())
}

/// The names of all regular files in the archive, in archive order.
pub fn list(path: &Path) -> Result<Vec<String>, DatasetError> {
    let mut names = Vec::new();
    for_each(path, |member, _| {
        names.push(member.to_string());
        Ok(true)
    })?;
    Ok(names)
}

/// The bytes of the `wanted` members (one pass over the archive); a missing member is an
/// error naming it.
pub fn read(path: &Path, wanted: &[&str]) -> Result<HashMap<String, Vec<u8>>, DatasetError> {
    let mut found = HashMap::with_capacity(wanted.len());
    for_each(path, |member, entry| {
        if wanted.contains(&member) {
            let mut bytes = Vec::new();
            entry.read_to_end(&mut bytes)?;
            found.insert(member.to_string(), bytes);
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
