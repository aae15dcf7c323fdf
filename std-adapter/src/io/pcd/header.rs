//! The PCD header (PCL's file-format spec, versions 0.5–0.7): the text lines before `DATA`,
//! checked for consistency before any data is touched.

use super::{Encoding, PcdError};
use crate::bounded_read::excerpt;

/// How a field's bytes are to be read (`TYPE` letter).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// `I`: signed integer.
    Int,
    /// `U`: unsigned integer.
    Uint,
    /// `F`: IEEE float.
    Float,
}

/// One `FIELDS` entry with its `SIZE`, `TYPE` and `COUNT`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Field {
    /// Field name (`x`, `rgb`, `normal_x`, `_` for padding, ...).
    pub name: String,
    /// Bytes per element: 1, 2, 4 or 8.
    pub size: usize,
    /// Element type.
    pub kind: Kind,
    /// Elements per point.
    pub count: usize,
    /// Byte offset of the field within a packed point.
    pub offset: usize,
    /// Index of the field's first element among a point's values (ASCII column).
    pub column: usize,
}

/// A parsed and validated header.
#[derive(Debug, Clone, PartialEq)]
pub struct Header {
    /// The fields, in file order.
    pub fields: Vec<Field>,
    /// `WIDTH`.
    pub width: usize,
    /// `HEIGHT` (1 for unorganised clouds).
    pub height: usize,
    /// `WIDTH × HEIGHT`, equal to `POINTS` when given.
    pub points: usize,
    /// `VIEWPOINT`: translation then quaternion (w, x, y, z).
    pub viewpoint: [f32; 7],
    /// The `DATA` encoding.
    pub encoding: Encoding,
    /// Bytes of one packed point (sum of size × count).
    pub point_size: usize,
    /// Values per point (sum of counts; ASCII columns).
    pub values: usize,
}

impl Header {
    /// The field called `name`, if any.
    pub fn field(&self, name: &str) -> Option<&Field> {
        self.fields.iter().find(|f| f.name == name)
    }
}

/// Longest header line accepted (64 KiB: a FIELDS line of thousands of fields fits): a
/// file that is not a PCD fails on its first line without scanning it whole.
pub const MAX_HEADER_LINE: usize = 64 << 10;

/// Parses the header at the start of `bytes`; returns it and the offset where data starts.
pub fn parse(bytes: &[u8]) -> Result<(Header, usize), PcdError> {
    let mut names: Option<Vec<String>> = None;
    let mut sizes: Option<Vec<usize>> = None;
    let mut kinds: Option<Vec<Kind>> = None;
    let mut counts: Option<Vec<usize>> = None;
    let (mut width, mut height, mut points) = (None, None, None);
    let mut viewpoint = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0];
    let mut pos = 0;
    let mut line_no = 0;
    loop {
        line_no += 1;
        let rest = bytes.get(pos..).unwrap_or_default();
        if rest.is_empty() {
            return Err(PcdError::Header {
                line: line_no,
                problem: "no DATA line".into(),
            });
        }
        let window = rest.get(..MAX_HEADER_LINE).unwrap_or(rest);
        let end = match window.iter().position(|&b| b == b'\n') {
            Some(i) => i + 1,
            None if rest.len() > MAX_HEADER_LINE => {
                return Err(PcdError::Header {
                    line: line_no,
                    problem: format!(
                        "longer than {MAX_HEADER_LINE} bytes (not a PCD header): {}",
                        excerpt(rest)
                    ),
                });
            }
            None => rest.len(),
        };
        let raw = rest.get(..end).unwrap_or_default();
        pos += end;
        let text = std::str::from_utf8(raw).map_err(|_| PcdError::Header {
            line: line_no,
            problem: "not text".into(),
        })?;
        let mut tokens = text.split_whitespace();
        let Some(key) = tokens.next() else { continue };
        if key.starts_with('#') {
            continue;
        }
        let values: Vec<&str> = tokens.collect();
        let bad = |problem: String| PcdError::Header {
            line: line_no,
            problem,
        };
        match key {
            "VERSION" => {}
            "FIELDS" | "COLUMNS" => names = Some(values.iter().map(|s| s.to_string()).collect()),
            "SIZE" => {
                sizes = Some(
                    numbers(&values)
                        .map_err(|v| bad(format!("bad SIZE {}", excerpt(v.as_bytes()))))?,
                )
            }
            "COUNT" => {
                counts = Some(
                    numbers(&values)
                        .map_err(|v| bad(format!("bad COUNT {}", excerpt(v.as_bytes()))))?,
                )
            }
            "TYPE" => {
                let parsed = values.iter().map(|t| match *t {
                    "I" => Ok(Kind::Int),
                    "U" => Ok(Kind::Uint),
                    "F" => Ok(Kind::Float),
                    other => Err(bad(format!(
                        "unknown TYPE {} (expected I, U or F)",
                        excerpt(other.as_bytes())
                    ))),
                });
                kinds = Some(parsed.collect::<Result<_, _>>()?);
            }
            "WIDTH" => width = Some(single(&values).ok_or_else(|| bad("bad WIDTH".into()))?),
            "HEIGHT" => height = Some(single(&values).ok_or_else(|| bad("bad HEIGHT".into()))?),
            "POINTS" => points = Some(single(&values).ok_or_else(|| bad("bad POINTS".into()))?),
            "VIEWPOINT" => {
                let parsed: Vec<f32> = values.iter().filter_map(|v| v.parse().ok()).collect();
                viewpoint = parsed
                    .try_into()
                    .map_err(|_| bad("VIEWPOINT needs 7 numbers".into()))?;
            }
            "DATA" => {
                let encoding = match values.first().copied() {
                    Some("ascii") => Encoding::Ascii,
                    Some("binary") => Encoding::Binary,
                    Some("binary_compressed") => Encoding::BinaryCompressed,
                    other => {
                        let other = other.unwrap_or_default().as_bytes();
                        return Err(bad(format!("unknown DATA encoding {}", excerpt(other))));
                    }
                };
                let header = assemble(
                    names,
                    sizes,
                    kinds,
                    counts,
                    (width, height, points),
                    viewpoint,
                    encoding,
                )
                .map_err(bad)?;
                return Ok((header, pos));
            }
            other => {
                return Err(bad(format!(
                    "unknown header key {}",
                    excerpt(other.as_bytes())
                )));
            }
        }
    }
}

/// Checks the header lines against each other and lays the fields out.
fn assemble(
    names: Option<Vec<String>>,
    sizes: Option<Vec<usize>>,
    kinds: Option<Vec<Kind>>,
    counts: Option<Vec<usize>>,
    (width, height, points): (Option<usize>, Option<usize>, Option<usize>),
    viewpoint: [f32; 7],
    encoding: Encoding,
) -> Result<Header, String> {
    let names = names.ok_or("no FIELDS line")?;
    let n = names.len();
    let sizes = sizes.ok_or("no SIZE line")?;
    // v0.5 files may omit TYPE (all floats) and COUNT (all 1).
    let kinds = kinds.unwrap_or_else(|| vec![Kind::Float; n]);
    let counts = counts.unwrap_or_else(|| vec![1; n]);
    if sizes.len() != n || kinds.len() != n || counts.len() != n {
        return Err(format!(
            "{n} FIELDS but {} SIZE, {} TYPE and {} COUNT entries",
            sizes.len(),
            kinds.len(),
            counts.len()
        ));
    }
    let mut fields = Vec::with_capacity(n);
    let (mut offset, mut column) = (0usize, 0usize);
    for (((name, size), kind), count) in names.into_iter().zip(sizes).zip(kinds).zip(counts) {
        let valid = match kind {
            Kind::Float => matches!(size, 4 | 8),
            Kind::Int | Kind::Uint => matches!(size, 1 | 2 | 4 | 8),
        };
        if !valid {
            return Err(format!(
                "field {}: SIZE {size} is not valid for TYPE {kind:?}",
                excerpt(name.as_bytes())
            ));
        }
        if count == 0 {
            return Err(format!("field {}: COUNT 0", excerpt(name.as_bytes())));
        }
        let bytes = size.checked_mul(count).ok_or("field too large")?;
        fields.push(Field {
            name,
            size,
            kind,
            count,
            offset,
            column,
        });
        offset = offset.checked_add(bytes).ok_or("point too large")?;
        column = column.checked_add(count).ok_or("point too large")?;
    }
    for required in ["x", "y", "z"] {
        if !fields.iter().any(|f| f.name == required) {
            return Err(format!("no {required} field"));
        }
    }
    let (width, height) = match (width, height, points) {
        (Some(w), h, _) => (w, h.unwrap_or(1)),
        (None, None, Some(p)) => (p, 1),
        _ => return Err("no WIDTH line".into()),
    };
    let total = width
        .checked_mul(height)
        .ok_or("WIDTH × HEIGHT overflows")?;
    if let Some(p) = points
        && p != total
    {
        return Err(format!(
            "POINTS {p} disagrees with WIDTH × HEIGHT = {width} × {height}"
        ));
    }
    Ok(Header {
        fields,
        width,
        height,
        points: total,
        viewpoint,
        encoding,
        point_size: offset,
        values: column,
    })
}

/// Parses every value as an unsigned number; on failure returns the bad token.
fn numbers(values: &[&str]) -> Result<Vec<usize>, String> {
    values
        .iter()
        .map(|v| v.parse().map_err(|_| v.to_string()))
        .collect()
}

/// The only value of a one-number line.
fn single(values: &[&str]) -> Option<usize> {
    match values {
        [v] => v.parse().ok(),
        _ => None,
    }
}
