//! LZF (liblzf's format), the codec of PCD's `DATA binary_compressed` section.
//!
//! Written here rather than taken from a crate: the `lzf` crate is deprecated and uses
//! `unsafe`, pcd-rs keeps its codec private, and `lzf-rust` (safe, but a single 0.1
//! release) decodes into a buffer the caller sizes up front, which for PCD means sizing it
//! from the file's unverified size word; this decoder grows its output only as the stream
//! produces bytes. The format is liblzf's:
//!
//! * a control byte `c < 32` starts a literal run of `c + 1` bytes that follow it;
//! * otherwise `len = c >> 5` (7 means "7 + the next byte") and the back reference copies
//!   `len + 2` bytes from `((c & 0x1f) << 8 | next byte) + 1` bytes behind the output end.
//!
//! Decompression never writes past the announced size and never panics on corrupt input;
//! compression is a greedy single-hash matcher whose output liblzf (and so PCL) decodes.

use thiserror::Error;

/// What is wrong with an LZF stream.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum LzfError {
    /// A literal run or back reference needs more input bytes than the stream has.
    #[error("LZF stream truncated at byte {at}")]
    Truncated {
        /// Offset in the compressed stream.
        at: usize,
    },
    /// A back reference points before the start of the output.
    #[error("LZF back reference at byte {at} points before the start of the output")]
    BadReference {
        /// Offset in the compressed stream.
        at: usize,
    },
    /// The stream decodes to a different length than announced.
    #[error("LZF stream decodes to {got} bytes, {expected} were announced")]
    WrongLength {
        /// Announced decompressed length.
        expected: usize,
        /// Length the stream produced (or would exceed).
        got: usize,
    },
}

/// Longest literal run one control byte can announce.
const MAX_LITERAL: usize = 32;
/// Farthest back reference (offset − 1 fits 13 bits).
const MAX_OFFSET: usize = 1 << 13;
/// Longest back reference: `7 + 255 + 2` bytes.
const MAX_MATCH: usize = 264;
/// log2 of the compressor's hash-table size.
const HASH_LOG: u32 = 14;

/// Output bytes reserved up front per input byte: typical PCD data compresses 2–4×, and the
/// buffer grows past this only as the stream actually produces bytes.
const RESERVE_RATIO: usize = 4;

/// Decompresses `input` into exactly `expected_len` bytes.
///
/// `expected_len` only caps the output: the buffer starts at `RESERVE_RATIO` × the input
/// length and grows with what the stream produces, so an announced length the stream does
/// not back (a corrupt PCD size word) fails without allocating it.
pub fn decompress(input: &[u8], expected_len: usize) -> Result<Vec<u8>, LzfError> {
    let mut out = Vec::with_capacity(expected_len.min(input.len().saturating_mul(RESERVE_RATIO)));
    let mut pos = 0;
    while let Some(&ctrl) = input.get(pos) {
        let at = pos;
        pos += 1;
        let ctrl = usize::from(ctrl);
        if ctrl < 32 {
            let run = input
                .get(pos..pos + ctrl + 1)
                .ok_or(LzfError::Truncated { at })?;
            if out.len() + run.len() > expected_len {
                return Err(LzfError::WrongLength {
                    expected: expected_len,
                    got: out.len() + run.len(),
                });
            }
            out.extend_from_slice(run);
            pos += ctrl + 1;
            continue;
        }
        let mut len = ctrl >> 5;
        if len == 7 {
            len += usize::from(*input.get(pos).ok_or(LzfError::Truncated { at })?);
            pos += 1;
        }
        let low = usize::from(*input.get(pos).ok_or(LzfError::Truncated { at })?);
        pos += 1;
        let offset = ((ctrl & 0x1f) << 8 | low) + 1;
        let start = out
            .len()
            .checked_sub(offset)
            .ok_or(LzfError::BadReference { at })?;
        let len = len + 2;
        if out.len() + len > expected_len {
            return Err(LzfError::WrongLength {
                expected: expected_len,
                got: out.len() + len,
            });
        }
        // Byte by byte: a reference may overlap the bytes it produces (run-length style).
        for i in start..start + len {
            let byte = out.get(i).copied().ok_or(LzfError::BadReference { at })?;
            out.push(byte);
        }
    }
    if out.len() == expected_len {
        Ok(out)
    } else {
        Err(LzfError::WrongLength {
            expected: expected_len,
            got: out.len(),
        })
    }
}

/// Compresses `input` into an LZF stream (at most `input.len() + input.len() / 32 + 1`
/// bytes).
pub fn compress(input: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(input.len() / 2 + 16);
    let mut table = vec![usize::MAX; 1 << HASH_LOG];
    let mut literal_start = 0;
    let mut pos = 0;
    while pos + 2 < input.len() {
        let key = [input[pos], input[pos + 1], input[pos + 2]];
        let slot = hash(key);
        let candidate = table[slot];
        table[slot] = pos;
        let offset = pos.wrapping_sub(candidate);
        if candidate != usize::MAX && offset <= MAX_OFFSET && input[candidate..candidate + 3] == key
        {
            let limit = (input.len() - pos).min(MAX_MATCH);
            let len = (3..limit)
                .find(|&l| input[candidate + l] != input[pos + l])
                .unwrap_or(limit);
            flush_literals(&mut out, &input[literal_start..pos]);
            let (code, off) = (len - 2, offset - 1);
            if code < 7 {
                out.push(((code << 5) | (off >> 8)) as u8);
            } else {
                out.push(((7 << 5) | (off >> 8)) as u8);
                out.push((code - 7) as u8);
            }
            out.push((off & 0xff) as u8);
            pos += len;
            literal_start = pos;
        } else {
            pos += 1;
        }
    }
    flush_literals(&mut out, &input[literal_start..]);
    out
}

/// Writes `bytes` as literal runs of at most [`MAX_LITERAL`] bytes.
fn flush_literals(out: &mut Vec<u8>, bytes: &[u8]) {
    for run in bytes.chunks(MAX_LITERAL) {
        out.push((run.len() - 1) as u8);
        out.extend_from_slice(run);
    }
}

/// Multiplicative hash of three bytes into the compressor's table.
fn hash(key: [u8; 3]) -> usize {
    let v = u32::from(key[0]) << 16 | u32::from(key[1]) << 8 | u32::from(key[2]);
    (v.wrapping_mul(2_654_435_761) >> (32 - HASH_LOG)) as usize
}

#[cfg(test)]
mod tests {
    use super::*;

    fn round_trip(data: &[u8]) {
        let packed = compress(data);
        assert!(packed.len() <= data.len() + data.len() / 32 + 1);
        assert_eq!(decompress(&packed, data.len()).unwrap(), data);
    }

    #[test]
    fn round_trips_empty_short_repetitive_and_noisy_data() {
        round_trip(b"");
        round_trip(b"ab");
        round_trip(&[7u8; 10_000]);
        let text: Vec<u8> = b"the quick brown fox "
            .iter()
            .copied()
            .cycle()
            .take(5000)
            .collect();
        round_trip(&text);
        let mut state = 12345u32;
        let noise: Vec<u8> = (0..3000)
            .map(|_| {
                state = state.wrapping_mul(1_103_515_245).wrapping_add(12345);
                (state >> 16) as u8
            })
            .collect();
        round_trip(&noise);
    }

    #[test]
    fn repetitive_data_shrinks() {
        assert!(compress(&[0u8; 4096]).len() < 100);
    }

    #[test]
    fn decodes_a_hand_made_stream_with_overlapping_reference() {
        // literal "ab", then a reference of 5 bytes at offset 2: "ababa"
        let stream = [1, b'a', b'b', (3 << 5), 1];
        assert_eq!(decompress(&stream, 7).unwrap(), b"abababa");
    }

    #[test]
    fn rejects_corrupt_streams() {
        assert_eq!(
            decompress(&[5, b'a'], 6),
            Err(LzfError::Truncated { at: 0 })
        );
        assert_eq!(
            decompress(&[0, b'a', 0x20, 5], 4),
            Err(LzfError::BadReference { at: 2 })
        );
        assert_eq!(
            decompress(&[0, b'a'], 3),
            Err(LzfError::WrongLength {
                expected: 3,
                got: 1
            })
        );
        assert_eq!(
            decompress(&[2, b'a', b'b', b'c'], 2),
            Err(LzfError::WrongLength {
                expected: 2,
                got: 3
            })
        );
        assert_eq!(decompress(&[0xe0], 10), Err(LzfError::Truncated { at: 0 }));
    }

    #[test]
    fn an_announced_length_the_stream_does_not_back_is_not_allocated() {
        // Reserving the announced 2^62 bytes up front would abort the test process.
        assert_eq!(
            decompress(&[1, b'a', b'b'], 1 << 62),
            Err(LzfError::WrongLength {
                expected: 1 << 62,
                got: 2
            })
        );
    }
}
