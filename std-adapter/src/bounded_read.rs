//! Reading untrusted files within bounds: only regular files are opened (a FIFO or a device
//! would hang or never end), every read stops at an explicit size limit, and error messages
//! quote at most a short printable excerpt of the offending bytes.
//!
//! Each format adds its own limit derived from what it declares (a PCD's points × point
//! size, a memory file's header length, a tar member's size); this module holds the global
//! cap above all of them, [`read_limit`]: 256 MiB unless the environment variable
//! `LENSE_MAX_INPUT` (bytes, or with a `K`, `M` or `G` suffix) or [`set_read_limit`] says
//! otherwise. See `RELIABILITY.md` for what each bound was measured against.

use std::fs::File;
use std::io::{self, Read};
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};

/// The global cap when `LENSE_MAX_INPUT` is not set: 256 MiB.
pub const DEFAULT_READ_LIMIT: u64 = 256 << 20;

/// The environment variable that sets the global cap.
pub const LIMIT_VARIABLE: &str = "LENSE_MAX_INPUT";

/// 0: not yet decided (read from the environment on first use).
static LIMIT: AtomicU64 = AtomicU64::new(0);

/// The largest number of bytes one file, archive member or decompressed stream may have.
pub fn read_limit() -> u64 {
    match LIMIT.load(Ordering::Relaxed) {
        0 => {
            let limit = std::env::var(LIMIT_VARIABLE)
                .ok()
                .and_then(|v| parse_size(&v))
                .unwrap_or(DEFAULT_READ_LIMIT);
            LIMIT.store(limit, Ordering::Relaxed);
            limit
        }
        limit => limit,
    }
}

/// Sets the global cap for this process (`0` restores the default / environment value).
pub fn set_read_limit(bytes: u64) {
    LIMIT.store(bytes, Ordering::Relaxed);
}

/// `"300"`, `"64K"`, `"512M"`, `"2G"` (powers of 1024) as bytes; `None` if malformed or 0.
pub fn parse_size(text: &str) -> Option<u64> {
    let text = text.trim();
    let (digits, shift) = match text.as_bytes().last()?.to_ascii_uppercase() {
        b'K' => (&text[..text.len() - 1], 10),
        b'M' => (&text[..text.len() - 1], 20),
        b'G' => (&text[..text.len() - 1], 30),
        _ => (text, 0),
    };
    let n: u64 = digits.trim().parse().ok()?;
    n.checked_mul(1 << shift).filter(|&b| b > 0)
}

/// The error for `size` bytes of `what` above `limit`.
pub fn too_large(what: &str, size: u64, limit: u64) -> io::Error {
    io::Error::new(
        io::ErrorKind::InvalidData,
        format!(
            "{what} is {size} bytes, above the read limit of {limit} bytes \
             (set {LIMIT_VARIABLE}, e.g. {LIMIT_VARIABLE}=1G, to raise it)"
        ),
    )
}

/// Opens `path` for reading only if it is a regular file (following symlinks). The open
/// itself never blocks: a FIFO is opened non-blocking, then refused.
pub fn open_regular(path: &Path) -> io::Result<File> {
    let mut options = std::fs::OpenOptions::new();
    options.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        options.custom_flags(libc::O_NONBLOCK);
    }
    let file = options.open(path)?;
    let kind = file.metadata()?.file_type();
    if kind.is_file() {
        Ok(file)
    } else {
        Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!(
                "is {}, not a regular file: refused before reading",
                describe_kind(kind)
            ),
        ))
    }
}

fn describe_kind(kind: std::fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if kind.is_fifo() {
            return "a FIFO (named pipe)";
        }
        if kind.is_char_device() {
            return "a character device";
        }
        if kind.is_block_device() {
            return "a block device";
        }
        if kind.is_socket() {
            return "a socket";
        }
    }
    if kind.is_dir() {
        "a folder"
    } else {
        "a special file"
    }
}

/// Reads the regular file `path` whole if it has at most `limit` bytes (and at most
/// [`read_limit`]); the size is checked before any byte is read, and again while reading
/// (a file that grows meanwhile is cut at the limit and refused).
pub fn read_file(path: &Path, limit: u64) -> io::Result<Vec<u8>> {
    let file = open_regular(path)?;
    read_bounded(file, "the file", limit)
}

/// Reads `reader` to its end, refusing (as [`too_large`] for `what`) more than
/// `min(limit, read_limit())` bytes. When the reader is a file its length is checked first.
pub fn read_bounded(reader: impl Read + MaybeSized, what: &str, limit: u64) -> io::Result<Vec<u8>> {
    let limit = limit.min(read_limit());
    let declared = reader.declared_len();
    if let Some(size) = declared
        && size > limit
    {
        return Err(too_large(what, size, limit));
    }
    let capacity = usize::try_from(declared.unwrap_or(0).min(limit)).unwrap_or(0);
    let mut bytes = Vec::with_capacity(capacity);
    reader
        .take(limit.saturating_add(1))
        .read_to_end(&mut bytes)?;
    if bytes.len() as u64 > limit {
        return Err(too_large(what, bytes.len() as u64, limit));
    }
    Ok(bytes)
}

/// A reader that may know its length before reading (a file's metadata).
pub trait MaybeSized {
    /// The length, if known without reading.
    fn declared_len(&self) -> Option<u64>;
}

impl MaybeSized for File {
    fn declared_len(&self) -> Option<u64> {
        self.metadata().ok().map(|m| m.len())
    }
}

impl<R: Read> MaybeSized for Unsized<R> {
    fn declared_len(&self) -> Option<u64> {
        None
    }
}

/// A reader of unknown length (a stream) for [`read_bounded`].
pub struct Unsized<R>(pub R);

impl<R: Read> Read for Unsized<R> {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        self.0.read(buf)
    }
}

/// Longest excerpt of offending input an error message quotes, in bytes of input.
pub const EXCERPT_LEN: usize = 40;

/// At most [`EXCERPT_LEN`] bytes of `bytes`, quoted, with every non-printable byte escaped
/// (`\0`, `\x1b`, ...) and the total length stated when cut: `"\0\0\0…" (104857600 bytes)`.
pub fn excerpt(bytes: &[u8]) -> String {
    let head = bytes.get(..EXCERPT_LEN).unwrap_or(bytes);
    let quoted: String = head.escape_ascii().to_string();
    if head.len() < bytes.len() {
        format!("\"{quoted}…\" ({} bytes)", bytes.len())
    } else {
        format!("\"{quoted}\"")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse_with_suffixes() {
        assert_eq!(parse_size("300"), Some(300));
        assert_eq!(parse_size("64k"), Some(64 << 10));
        assert_eq!(parse_size(" 512M "), Some(512 << 20));
        assert_eq!(parse_size("2G"), Some(2 << 30));
        assert_eq!(parse_size("0"), None);
        assert_eq!(parse_size("lots"), None);
        assert_eq!(parse_size(""), None);
    }

    #[test]
    fn excerpts_are_short_and_printable() {
        let zeros = vec![0u8; 100 << 20];
        let e = excerpt(&zeros);
        assert!(e.len() < 200, "{}", e.len());
        assert!(e.contains("\\x00") && e.contains("104857600 bytes"), "{e}");
        assert_eq!(excerpt(b"FIELDS"), "\"FIELDS\"");
        let escape = excerpt(b"a\x1b[31mb\n");
        assert!(
            !escape.contains('\x1b') && !escape.contains('\n'),
            "{escape}"
        );
    }

    #[test]
    fn reads_within_the_limit_and_refuses_above_it() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("f.bin");
        std::fs::write(&path, vec![7u8; 1000]).unwrap();
        assert_eq!(read_file(&path, 1000).unwrap().len(), 1000);
        let err = read_file(&path, 999).unwrap_err().to_string();
        assert!(
            err.contains("1000 bytes") && err.contains("999") && err.contains(LIMIT_VARIABLE),
            "{err}"
        );
        // A stream of unknown length is cut at the limit, never read further.
        let endless = Unsized(io::repeat(0));
        let err = read_bounded(endless, "the stream", 4096).unwrap_err();
        assert!(err.to_string().contains("4097 bytes"), "{err}");
    }

    #[cfg(unix)]
    #[test]
    fn special_files_are_refused_without_blocking() {
        let dir = tempfile::tempdir().unwrap();
        let fifo = dir.path().join("view.pcd");
        let made = std::process::Command::new("mkfifo").arg(&fifo).status();
        assert!(made.unwrap().success());
        let err = read_file(&fifo, 1 << 20).unwrap_err().to_string();
        assert!(err.contains("FIFO"), "{err}");
        let err = read_file(Path::new("/dev/zero"), 1 << 20)
            .unwrap_err()
            .to_string();
        assert!(err.contains("character device"), "{err}");
        let err = read_file(dir.path(), 1 << 20).unwrap_err().to_string();
        assert!(err.contains("folder") || err.contains("directory"), "{err}");
    }
}
