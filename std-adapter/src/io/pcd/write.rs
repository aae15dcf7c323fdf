//! PCD writer: `x y z rgb [normal_x normal_y normal_z] [curvature]`, every field `F 4`, in any
//! of the three encodings (PCL's layout for each).

use std::fmt::Write as _;

use super::{Encoding, PcdError};
use crate::io::{PointCloud, lzf};

/// The bytes of a PCD v0.7 file holding `cloud`.
///
/// Colour is always written, as PCL's float-packed `rgb`, so a cloud read back equals the
/// one written. Fails only when `normals` or `curvatures` are not aligned with `points`.
pub fn to_bytes(cloud: &PointCloud, encoding: Encoding) -> Result<Vec<u8>, PcdError> {
    let n = cloud.points.len();
    let aligned = |what, len| {
        if len == n {
            Ok(())
        } else {
            Err(PcdError::Misaligned {
                what,
                len,
                points: n,
            })
        }
    };
    if let Some(normals) = &cloud.normals {
        aligned("normals", normals.len())?;
    }
    if let Some(curvatures) = &cloud.curvatures {
        aligned("curvatures", curvatures.len())?;
    }
    let mut names = vec!["x", "y", "z", "rgb"];
    if cloud.normals.is_some() {
        names.extend(["normal_x", "normal_y", "normal_z"]);
    }
    if cloud.curvatures.is_some() {
        names.push("curvature");
    }
    let columns = names.len();
    // The values as f32 bit patterns, point-major.
    let mut values = Vec::with_capacity(n * columns);
    for (i, p) in cloud.points.iter().enumerate() {
        let rgb = u32::from_le_bytes([p.b, p.g, p.r, 0]);
        values.extend([p.x.to_bits(), p.y.to_bits(), p.z.to_bits(), rgb]);
        if let Some(normal) = cloud.normals.as_ref().and_then(|v| v.get(i)) {
            values.extend(normal.map(f32::to_bits));
        }
        if let Some(c) = cloud.curvatures.as_ref().and_then(|v| v.get(i)) {
            values.push(c.to_bits());
        }
    }
    let mut out = header(&names, n, cloud.viewpoint, encoding).into_bytes();
    match encoding {
        Encoding::Ascii => {
            let mut text = String::with_capacity(n * columns * 12);
            for row in values.chunks(columns) {
                for (j, &bits) in row.iter().enumerate() {
                    let v = f32::from_bits(bits);
                    let sep = if j == 0 { "" } else { " " };
                    // Packed colours are subnormal floats: exponent form keeps them short;
                    // both forms print the shortest text that reads back to the same bits.
                    let _ = if j == 3 {
                        write!(text, "{sep}{v:e}")
                    } else {
                        write!(text, "{sep}{v}")
                    };
                }
                text.push('\n');
            }
            out.extend_from_slice(text.as_bytes());
        }
        Encoding::Binary => values
            .iter()
            .for_each(|v| out.extend_from_slice(&v.to_le_bytes())),
        Encoding::BinaryCompressed => {
            let mut raw = Vec::with_capacity(values.len() * 4);
            for j in 0..columns {
                for row in values.chunks(columns) {
                    raw.extend_from_slice(&row.get(j).copied().unwrap_or_default().to_le_bytes());
                }
            }
            let packed = lzf::compress(&raw);
            for size in [packed.len(), raw.len()] {
                let size = u32::try_from(size).map_err(|_| {
                    PcdError::CompressedSizes(format!(
                        "{size} bytes exceed the format's 4 GiB limit"
                    ))
                })?;
                out.extend_from_slice(&size.to_le_bytes());
            }
            out.extend_from_slice(&packed);
        }
    }
    Ok(out)
}

/// The header text, ending with the `DATA` line.
fn header(names: &[&str], points: usize, viewpoint: [f32; 3], encoding: Encoding) -> String {
    let repeat = |s: &str| vec![s; names.len()].join(" ");
    let data = match encoding {
        Encoding::Ascii => "ascii",
        Encoding::Binary => "binary",
        Encoding::BinaryCompressed => "binary_compressed",
    };
    let [vx, vy, vz] = viewpoint;
    format!(
        "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS {}\nSIZE {}\nTYPE {}\n\
         COUNT {}\nWIDTH {points}\nHEIGHT 1\nVIEWPOINT {vx} {vy} {vz} 1 0 0 0\nPOINTS {points}\n\
         DATA {data}\n",
        names.join(" "),
        repeat("4"),
        repeat("F"),
        repeat("1"),
    )
}
