//! PLY files (Turk's polygon format): `ascii`, `binary_little_endian` and
//! `binary_big_endian`, with vertex colours, normals and polygon faces.
//!
//! [`read_mesh`] gives the vertices, colours and triangulated faces (the synthetic
//! generator's meshes); [`parse_cloud`] (through [`crate::io::read_cloud`]) gives the vertices
//! as points. Own parser rather than ply-rs (unmaintained since 2020, one hash map per
//! element instance, a `Read` stream that cannot bound allocations by the input size).
//!
//! Vertex properties used: `x y z` (required), `nx ny nz`, `red green blue` (or `r g b`,
//! `diffuse_red ...`; integer types are 0–255, float types 0–1). Faces: the list
//! `vertex_indices` (or `vertex_index`), polygons fan-triangulated. Other elements and
//! properties are read past and ignored.

use std::path::Path;

use lense_core::Point;
use thiserror::Error;

use super::{IoError, PointCloud};

/// A triangle mesh with optional per-vertex colours.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Mesh {
    /// Vertex positions (file units, usually metres).
    pub vertices: Vec<[f32; 3]>,
    /// Per-vertex colours, if the file has them.
    pub colors: Option<Vec<[u8; 3]>>,
    /// Triangles as indices into `vertices` (all checked in range).
    pub faces: Vec<[u32; 3]>,
}

/// What is wrong with PLY bytes.
#[derive(Debug, Error)]
pub enum PlyError {
    /// A header line is malformed or missing.
    #[error("PLY header line {line}: {problem}")]
    Header {
        /// 1-based line number.
        line: usize,
        /// The problem.
        problem: String,
    },
    /// The data section is shorter than the header announces, or holds a bad value.
    #[error("PLY data, element {} #{index}: {problem}", crate::bounded_read::excerpt(.element.as_bytes()))]
    Data {
        /// Element name (`vertex`, `face`, ...).
        element: String,
        /// Index of the instance being read.
        index: usize,
        /// The problem.
        problem: String,
    },
}

/// Reads a PLY file as a mesh.
pub fn read_mesh(path: &Path) -> Result<Mesh, IoError> {
    let bytes = crate::bounded_read::read_file(path, u64::MAX).map_err(|cause| IoError::Os {
        path: path.into(),
        cause,
    })?;
    parse_mesh(&bytes).map_err(|cause| IoError::Ply {
        path: path.into(),
        cause,
    })
}

/// Parses PLY bytes as a mesh.
pub fn parse_mesh(bytes: &[u8]) -> Result<Mesh, PlyError> {
    Ok(parse(bytes)?.0)
}

/// Parses PLY bytes as a point cloud: the vertices, their colours (grey without) and
/// normals; vertices with a non-finite coordinate are dropped and counted.
pub fn parse_cloud(bytes: &[u8]) -> Result<PointCloud, PlyError> {
    let (mesh, normals) = parse(bytes)?;
    let mut cloud = PointCloud::default();
    let mut kept_normals = normals.as_ref().map(|n| Vec::with_capacity(n.len()));
    for (i, &[x, y, z]) in mesh.vertices.iter().enumerate() {
        if !(x.is_finite() && y.is_finite() && z.is_finite()) {
            cloud.dropped_non_finite += 1;
            continue;
        }
        cloud
            .points
            .push(match mesh.colors.as_ref().and_then(|c| c.get(i)) {
                Some(&[r, g, b]) => Point::xyz_rgb(x, y, z, r, g, b),
                None => Point::xyz(x, y, z),
            });
        if let (Some(kept), Some(n)) = (
            kept_normals.as_mut(),
            normals.as_ref().and_then(|n| n.get(i)),
        ) {
            kept.push(*n);
        }
    }
    cloud.normals = kept_normals;
    Ok(cloud)
}

/// Scalar property types.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(name: &str) -> Option<Self> {
        Some(match name {
            "char" | "int8" => Scalar::I8,
            "uchar" | "uint8" => Scalar::U8,
            "short" | "int16" => Scalar::I16,
            "ushort" | "uint16" => Scalar::U16,
            "int" | "int32" => Scalar::I32,
            "uint" | "uint32" => Scalar::U32,
            "float" | "float32" => Scalar::F32,
            "double" | "float64" => Scalar::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }

    fn is_float(self) -> bool {
        matches!(self, Scalar::F32 | Scalar::F64)
    }
}

/// A property: a scalar, or a list with its count type.
#[derive(Debug, Clone)]
struct Property {
    name: String,
    count: Option<Scalar>,
    value: Scalar,
}

#[derive(Debug, Clone)]
struct Element {
    name: String,
    count: usize,
    properties: Vec<Property>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Format {
    Ascii,
    Little,
    Big,
}

/// Parses the header; returns the format, the elements and the offset of the data.
fn header(bytes: &[u8]) -> Result<(Format, Vec<Element>, usize), PlyError> {
    let mut format = None;
    let mut elements: Vec<Element> = Vec::new();
    let (mut pos, mut line) = (0, 0);
    loop {
        line += 1;
        let bad = |problem: &str| PlyError::Header {
            line,
            problem: problem.into(),
        };
        let rest = bytes.get(pos..).unwrap_or_default();
        let end = rest
            .iter()
            .position(|&b| b == b'\n')
            .ok_or_else(|| bad("no end_header line"))?;
        pos += end + 1;
        let text = std::str::from_utf8(rest.get(..end).unwrap_or_default())
            .map_err(|_| bad("not text"))?;
        let tokens: Vec<&str> = text.split_whitespace().collect();
        match tokens.as_slice() {
            ["ply"] if line == 1 => {}
            _ if line == 1 => return Err(bad("not a PLY file (no \"ply\" magic line)")),
            ["format", f, _] => {
                format = Some(match *f {
                    "ascii" => Format::Ascii,
                    "binary_little_endian" => Format::Little,
                    "binary_big_endian" => Format::Big,
                    _ => return Err(bad("unknown format")),
                })
            }
            ["comment", ..] | ["obj_info", ..] | [] => {}
            ["element", name, count] => {
                let count = count.parse().map_err(|_| bad("bad element count"))?;
                elements.push(Element {
                    name: name.to_string(),
                    count,
                    properties: Vec::new(),
                });
            }
            ["property", rest @ ..] => {
                let element = elements
                    .last_mut()
                    .ok_or_else(|| bad("property before any element"))?;
                let scalar = |t: &str| Scalar::parse(t).ok_or_else(|| bad("unknown property type"));
                element.properties.push(match rest {
                    ["list", count, value, name] => {
                        let count = scalar(count)?;
                        if count.is_float() {
                            return Err(bad("list count type must be an integer"));
                        }
                        Property {
                            name: name.to_string(),
                            count: Some(count),
                            value: scalar(value)?,
                        }
                    }
                    [value, name] => Property {
                        name: name.to_string(),
                        count: None,
                        value: scalar(value)?,
                    },
                    _ => return Err(bad("malformed property line")),
                });
            }
            ["end_header"] => {
                let format = format.ok_or_else(|| bad("no format line"))?;
                return Ok((format, elements, pos));
            }
            _ => return Err(bad("unknown header line")),
        }
    }
}

/// Reads values from the data section in the file's format.
struct Cursor<'a> {
    data: &'a [u8],
    pos: usize,
    format: Format,
}

impl Cursor<'_> {
    fn value(&mut self, ty: Scalar) -> Result<f64, String> {
        if self.format == Format::Ascii {
            let rest = self.data.get(self.pos..).unwrap_or_default();
            let start = rest
                .iter()
                .position(|b| !b.is_ascii_whitespace())
                .ok_or("data ends early")?;
            let len = rest
                .iter()
                .skip(start)
                .position(|b| b.is_ascii_whitespace())
                .unwrap_or(rest.len() - start);
            let token = rest.get(start..start + len).unwrap_or_default();
            self.pos += start + len;
            let text = std::str::from_utf8(token).map_err(|_| "not text")?;
            return text.parse().map_err(|_| {
                format!(
                    "{} is not a number",
                    crate::bounded_read::excerpt(text.as_bytes())
                )
            });
        }
        let size = ty.size();
        let raw = self
            .data
            .get(self.pos..self.pos + size)
            .ok_or("data ends early")?;
        self.pos += size;
        let mut b = [0u8; 8];
        b.iter_mut().zip(raw).for_each(|(d, s)| *d = *s);
        if self.format == Format::Big {
            b[..size].reverse();
        }
        Ok(match ty {
            Scalar::I8 => f64::from(b[0] as i8),
            Scalar::U8 => f64::from(b[0]),
            Scalar::I16 => f64::from(i16::from_le_bytes([b[0], b[1]])),
            Scalar::U16 => f64::from(u16::from_le_bytes([b[0], b[1]])),
            Scalar::I32 => f64::from(i32::from_le_bytes([b[0], b[1], b[2], b[3]])),
            Scalar::U32 => f64::from(u32::from_le_bytes([b[0], b[1], b[2], b[3]])),
            Scalar::F32 => f64::from(f32::from_le_bytes([b[0], b[1], b[2], b[3]])),
            Scalar::F64 => f64::from_le_bytes(b),
        })
    }

    /// Upper bound on how many instances of `element` the remaining data can hold, so a
    /// header's count never sizes an allocation beyond the file.
    fn capacity(&self, element: &Element) -> usize {
        let min_bytes = match self.format {
            Format::Ascii => 2 * element.properties.len(),
            _ => element
                .properties
                .iter()
                .map(|p| p.count.unwrap_or(p.value).size())
                .sum(),
        };
        element
            .count
            .min(self.data.len().saturating_sub(self.pos) / min_bytes.max(1))
    }
}

/// What a vertex property feeds.
#[derive(Debug, Clone, Copy)]
enum Role {
    Position(usize),
    Normal(usize),
    Colour(usize, bool),
    Unused,
}

fn role(p: &Property) -> Role {
    let colour = |i| Role::Colour(i, p.value.is_float());
    match (p.name.as_str(), p.count) {
        ("x", None) => Role::Position(0),
        ("y", None) => Role::Position(1),
        ("z", None) => Role::Position(2),
        ("nx", None) => Role::Normal(0),
        ("ny", None) => Role::Normal(1),
        ("nz", None) => Role::Normal(2),
        ("red" | "r" | "diffuse_red", None) => colour(0),
        ("green" | "g" | "diffuse_green", None) => colour(1),
        ("blue" | "b" | "diffuse_blue", None) => colour(2),
        _ => Role::Unused,
    }
}

/// The mesh and the vertex normals, if the file has `nx ny nz`.
type Parsed = (Mesh, Option<Vec<[f32; 3]>>);

fn parse(bytes: &[u8]) -> Result<Parsed, PlyError> {
    let (format, elements, start) = header(bytes)?;
    let mut cursor = Cursor {
        data: bytes,
        pos: start,
        format,
    };
    let mut mesh = Mesh::default();
    let mut normals = None;
    let mut seen_vertices = false;
    let mut polygon: Vec<u32> = Vec::new();
    for element in &elements {
        let err = |index, problem: String| PlyError::Data {
            element: element.name.clone(),
            index,
            problem,
        };
        let capacity = cursor.capacity(element);
        let roles: Vec<Role> = element.properties.iter().map(role).collect();
        let is_vertex = element.name == "vertex" && !seen_vertices;
        if is_vertex {
            seen_vertices = true;
            let has = |f: fn(Role) -> bool| roles.iter().filter(|r| f(**r)).count() == 3;
            if !has(|r| matches!(r, Role::Position(_))) {
                return Err(err(0, "vertices need x, y and z".into()));
            }
            mesh.vertices.reserve(capacity);
            if has(|r| matches!(r, Role::Colour(..))) {
                mesh.colors = Some(Vec::with_capacity(capacity));
            }
            if has(|r| matches!(r, Role::Normal(_))) {
                normals = Some(Vec::with_capacity(capacity));
            }
        }
        let is_face = element.name == "face";
        // An element without properties occupies no bytes: its instances need no reading,
        // and looping over a header's count of them (up to 2^64) would never end.
        let instances = if element.properties.is_empty() {
            0
        } else {
            element.count
        };
        for index in 0..instances {
            let (mut pos, mut normal, mut rgb) = ([0f32; 3], [0f32; 3], [0u8; 3]);
            for (property, role) in element.properties.iter().zip(&roles) {
                let Some(count_type) = property.count else {
                    let v = cursor.value(property.value).map_err(|p| err(index, p))?;
                    match role {
                        Role::Position(i) => pos[*i] = v as f32,
                        Role::Normal(i) => normal[*i] = v as f32,
                        Role::Colour(i, float) => {
                            rgb[*i] =
                                if *float { (v * 255.0).round() } else { v }.clamp(0.0, 255.0) as u8
                        }
                        Role::Unused => {}
                    }
                    continue;
                };
                let n = cursor.value(count_type).map_err(|p| err(index, p))?;
                let indices =
                    is_face && matches!(property.name.as_str(), "vertex_indices" | "vertex_index");
                polygon.clear();
                for _ in 0..n.max(0.0) as u64 {
                    let v = cursor.value(property.value).map_err(|p| err(index, p))?;
                    if indices {
                        let ok = v >= 0.0 && v.fract() == 0.0 && v < mesh.vertices.len() as f64;
                        if !ok {
                            return Err(err(index, format!("vertex index {v} out of range")));
                        }
                        polygon.push(v as u32);
                    }
                }
                if let [first, rest @ ..] = polygon.as_slice() {
                    mesh.faces
                        .extend(rest.windows(2).map(|w| [*first, w[0], w[1]]));
                }
            }
            if is_vertex {
                mesh.vertices.push(pos);
                if let Some(colors) = mesh.colors.as_mut() {
                    colors.push(rgb);
                }
                if let Some(normals) = normals.as_mut() {
                    normals.push(normal);
                }
            }
        }
    }
    if !seen_vertices {
        return Err(PlyError::Header {
            line: 1,
            problem: "no vertex element".into(),
        });
    }
    Ok((mesh, normals))
}

/// The PLY data encodings lense writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlyEncoding {
    /// One text line per vertex.
    Ascii,
    /// Packed little-endian records (`binary_little_endian`).
    BinaryLittleEndian,
}

/// The bytes of a PLY 1.0 file holding `cloud`'s points as vertices: `float x y z`,
/// `float nx ny nz` when the cloud has normals, `uchar red green blue`. A cloud read back
/// ([`parse_cloud`]) has the same points and normals; PLY has no sensor origin or curvature
/// field, so those are not kept. Fails only when `normals` is not aligned with `points`.
pub fn to_bytes(cloud: &PointCloud, encoding: PlyEncoding) -> Result<Vec<u8>, PlyError> {
    let normals = match &cloud.normals {
        Some(n) if n.len() != cloud.points.len() => {
            return Err(PlyError::Data {
                element: "vertex".into(),
                index: n.len().min(cloud.points.len()),
                problem: format!("{} normals for {} points", n.len(), cloud.points.len()),
            });
        }
        other => other.as_deref(),
    };
    let format = match encoding {
        PlyEncoding::Ascii => "ascii",
        PlyEncoding::BinaryLittleEndian => "binary_little_endian",
    };
    let mut out = format!(
        "ply\nformat {format} 1.0\ncomment written by lense\nelement vertex {}\n\
         property float x\nproperty float y\nproperty float z\n",
        cloud.points.len()
    );
    if normals.is_some() {
        out.push_str("property float nx\nproperty float ny\nproperty float nz\n");
    }
    out.push_str("property uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n");
    let mut bytes = out.into_bytes();
    for (i, p) in cloud.points.iter().enumerate() {
        let normal = normals.and_then(|n| n.get(i));
        match encoding {
            PlyEncoding::Ascii => {
                // `{}` prints the shortest text that reads back to the same f32.
                let mut line = format!("{} {} {}", p.x, p.y, p.z);
                if let Some([nx, ny, nz]) = normal {
                    line.push_str(&format!(" {nx} {ny} {nz}"));
                }
                line.push_str(&format!(" {} {} {}\n", p.r, p.g, p.b));
                bytes.extend_from_slice(line.as_bytes());
            }
            PlyEncoding::BinaryLittleEndian => {
                for v in [p.x, p.y, p.z].iter().chain(normal.into_iter().flatten()) {
                    bytes.extend_from_slice(&v.to_le_bytes());
                }
                bytes.extend_from_slice(&[p.r, p.g, p.b]);
            }
        }
    }
    Ok(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEADER: &str = "element vertex 4\nproperty float x\nproperty float y\nproperty float z\n\
        property uchar red\nproperty uchar green\nproperty uchar blue\n\
        element face 2\nproperty list uchar int vertex_indices\nend_header\n";

    fn expected() -> Mesh {
        Mesh {
            vertices: vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [1.0, 1.0, 0.0],
                [0.0, 1.0, -0.5],
            ],
            colors: Some(vec![[255, 0, 0], [0, 255, 0], [0, 0, 255], [10, 20, 30]]),
            faces: vec![[0, 1, 2], [0, 2, 3], [3, 2, 1]],
        }
    }

    /// The expected mesh in a binary format: `swap` writes big-endian.
    fn binary(format: &str, big: bool) -> Vec<u8> {
        let mut out =
            format!("ply\nformat {format} 1.0\ncomment made by a test\n{HEADER}").into_bytes();
        let m = expected();
        let f32b = |v: f32| {
            if big {
                v.to_be_bytes()
            } else {
                v.to_le_bytes()
            }
        };
        let i32b = |v: i32| {
            if big {
                v.to_be_bytes()
            } else {
                v.to_le_bytes()
            }
        };
        for (v, c) in m.vertices.iter().zip(m.colors.as_ref().unwrap()) {
            v.iter().for_each(|x| out.extend(f32b(*x)));
            out.extend(c);
        }
        for face in [&[0, 1, 2, 3][..], &[3, 2, 1]] {
            out.push(face.len() as u8);
            face.iter().for_each(|i| out.extend(i32b(*i)));
        }
        out
    }

    #[test]
    fn reads_ascii_and_both_binary_endiannesses_alike() {
        let ascii = format!(
            "ply\nformat ascii 1.0\n{HEADER}0 0 0 255 0 0\n1 0 0 0 255 0\n1 1 0 0 0 255\n0 1 -0.5 10 20 30\n4 0 1 2 3\n3 3 2 1\n"
        );
        assert_eq!(parse_mesh(ascii.as_bytes()).unwrap(), expected());
        assert_eq!(
            parse_mesh(&binary("binary_little_endian", false)).unwrap(),
            expected()
        );
        assert_eq!(
            parse_mesh(&binary("binary_big_endian", true)).unwrap(),
            expected()
        );
    }

    #[test]
    fn cloud_view_keeps_colours_normals_and_drops_nan_vertices() {
        let text = "ply\nformat ascii 1.0\nelement vertex 3\nproperty double x\nproperty double y\n\
            property double z\nproperty float nx\nproperty float ny\nproperty float nz\n\
            property float red\nproperty float green\nproperty float blue\nproperty uchar alpha\n\
            end_header\n1 2 3 0 0 1 1 0.5 0 9\nnan 0 0 1 0 0 0 0 0 9\n4 5 6 0 1 0 0 0 1 9\n";
        let cloud = parse_cloud(text.as_bytes()).unwrap();
        assert_eq!(
            cloud.points,
            vec![
                Point::xyz_rgb(1.0, 2.0, 3.0, 255, 128, 0),
                Point::xyz_rgb(4.0, 5.0, 6.0, 0, 0, 255)
            ]
        );
        assert_eq!(cloud.normals, Some(vec![[0.0, 0.0, 1.0], [0.0, 1.0, 0.0]]));
        assert_eq!(cloud.dropped_non_finite, 1);
        let plain = "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n1 2 3\n";
        let cloud = parse_cloud(plain.as_bytes()).unwrap();
        assert_eq!(cloud.points, vec![Point::xyz(1.0, 2.0, 3.0)]);
        assert_eq!(cloud.normals, None);
        assert_eq!(parse_mesh(plain.as_bytes()).unwrap().colors, None);
    }

    fn error(bytes: &[u8]) -> String {
        parse_mesh(bytes).unwrap_err().to_string()
    }

    #[test]
    fn malformed_files_say_what_is_wrong() {
        assert_eq!(
            error(b"PCD\n"),
            "PLY header line 1: not a PLY file (no \"ply\" magic line)"
        );
        assert_eq!(
            error(b"ply\nformat ascii 1.0\n"),
            "PLY header line 3: no end_header line"
        );
        assert_eq!(
            error(b"ply\nformat ascii 1.0\nelement vertex 1\nproperty half x\nend_header\n"),
            "PLY header line 4: unknown property type"
        );
        assert_eq!(
            error(b"ply\nelement vertex 0\nend_header\n"),
            "PLY header line 3: no format line"
        );
        assert_eq!(
            error(b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\n1\n"),
            "PLY data, element \"vertex\" #0: vertices need x, y and z"
        );
        let mut truncated = binary("binary_little_endian", false);
        truncated.truncate(truncated.len() - 3);
        assert_eq!(
            error(&truncated),
            "PLY data, element \"face\" #1: data ends early"
        );
        let mut bad_index = binary("binary_big_endian", true);
        let n = bad_index.len();
        bad_index[n - 1] = 9;
        assert_eq!(
            error(&bad_index),
            "PLY data, element \"face\" #1: vertex index 9 out of range"
        );
        // A count of 4 billion vertices in a tiny file fails on the data, not on allocation.
        let absurd = b"ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\nproperty float y\nproperty float z\nend_header\n\0\0\0\0";
        assert_eq!(
            error(absurd),
            "PLY data, element \"vertex\" #0: data ends early"
        );
    }

    /// Regression: an element with no properties and a count near 2^64 made the reader
    /// loop for ever (found by the audit of issue 3; `lense perturb` on such a file hung).
    #[test]
    fn a_huge_count_of_an_empty_element_does_not_hang() {
        for format in ["ascii", "binary_little_endian", "binary_big_endian"] {
            let mut bytes = format!(
                "ply\nformat {format} 1.0\nelement junk 18000000000000000000\n\
                 element vertex 1\nproperty float x\nproperty float y\nproperty float z\n\
                 element junk2 18446744073709551615\nend_header\n"
            )
            .into_bytes();
            if format == "ascii" {
                bytes.extend(b"1 2 3\n");
            } else {
                let big = format == "binary_big_endian";
                for v in [1.0f32, 2.0, 3.0] {
                    bytes.extend(if big {
                        v.to_be_bytes()
                    } else {
                        v.to_le_bytes()
                    });
                }
            }
            // On a thread, so that a regression fails the test instead of hanging it.
            let (send, receive) = std::sync::mpsc::channel();
            std::thread::spawn(move || send.send(parse_cloud(&bytes).map(|c| c.points)));
            let points = receive
                .recv_timeout(std::time::Duration::from_secs(10))
                .unwrap_or_else(|_| panic!("{format}: still parsing after 10 s"));
            assert_eq!(points.unwrap(), vec![Point::xyz(1.0, 2.0, 3.0)], "{format}");
        }
    }

    proptest::proptest! {
        /// Mutated binary files give a cloud or an error, never a panic (`PROPTEST_CASES`
        /// sets the run length; issue 3's campaign ran 500 000 cases without failure).
        #[test]
        fn mutated_files_never_panic(
            edits in proptest::collection::vec((proptest::prelude::any::<proptest::sample::Index>(), proptest::prelude::any::<u8>()), 1..6),
            big in proptest::prelude::any::<bool>(),
        ) {
            let mut bytes = if big { binary("binary_big_endian", true) } else { binary("binary_little_endian", false) };
            for (at, byte) in edits {
                let i = at.index(bytes.len());
                bytes[i] = byte;
            }
            let _ = parse_cloud(&bytes);
        }
    }
}
