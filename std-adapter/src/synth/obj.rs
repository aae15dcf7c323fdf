//! Wavefront OBJ meshes with MTL materials (issue 3): every object of the file becomes a
//! part of the [`Model`], coloured by its material's diffuse texture (`map_Kd`, a PNG
//! sampled at the mesh's UV coordinates) when that file exists, else by its diffuse colour
//! (`Kd`), else by the file's vertex colours, else mid grey.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use super::mesh::{Colouring, DEFAULT_GREY, Mesh, MeshError, Model};

/// An OBJ file or one of its textures could not be used.
#[derive(Debug, thiserror::Error)]
pub enum ObjError {
    /// The OBJ file could not be read or parsed.
    #[error("{}: cannot load OBJ mesh: {cause}", path.display())]
    Load {
        /// The OBJ file.
        path: PathBuf,
        /// What the parser said.
        cause: tobj::LoadError,
    },
    /// A texture the material names exists but is not a readable PNG.
    #[error("{}: cannot read texture: {cause}", path.display())]
    Texture {
        /// The texture file.
        path: PathBuf,
        /// What the decoder said.
        cause: image::ImageError,
    },
    /// The mesh data is inconsistent.
    #[error("{}: {cause}", path.display())]
    Mesh {
        /// The OBJ file.
        path: PathBuf,
        /// What is wrong.
        cause: MeshError,
    },
}

/// Loads an OBJ file (and its MTL and textures, relative to the OBJ's folder) as a model.
pub fn load_obj(path: &Path) -> Result<Model, ObjError> {
    // Single-indexed triangles without points or lines: what a rasteriser draws.
    let options = tobj::GPU_LOAD_OPTIONS;
    let (objects, materials) = tobj::load_obj(path, &options).map_err(|cause| ObjError::Load {
        path: path.into(),
        cause,
    })?;
    // A missing or broken MTL file leaves the meshes uncoloured rather than unusable.
    let materials = materials.unwrap_or_default();
    let folder = path.parent().unwrap_or(Path::new("."));
    let mut textures: Vec<Option<Option<Arc<image::RgbImage>>>> = vec![None; materials.len()];
    let mut parts = Vec::with_capacity(objects.len());
    for object in objects {
        let mesh = object.mesh;
        let material = mesh
            .material_id
            .and_then(|id| materials.get(id).map(|m| (id, m)));
        let mut texture = None;
        if let Some((id, m)) = material
            && let Some(cached) = textures.get_mut(id)
        {
            if cached.is_none() {
                *cached = Some(load_texture(folder, m.diffuse_texture.as_deref())?);
            }
            texture = cached.clone().flatten();
        }
        let vertices = mesh.positions.len() / 3;
        let colouring = match (texture, material.and_then(|(_, m)| m.diffuse)) {
            (Some(texture), _) if mesh.texcoords.len() == 2 * vertices => Colouring::Textured {
                uvs: mesh
                    .texcoords
                    .chunks_exact(2)
                    .map(|t| [t[0], t[1]])
                    .collect(),
                texture,
            },
            (_, Some(kd)) => Colouring::Uniform(kd.map(unit_to_byte)),
            _ if mesh.vertex_color.len() == 3 * vertices => Colouring::PerVertex(
                mesh.vertex_color
                    .chunks_exact(3)
                    .map(|c| [c[0], c[1], c[2]].map(unit_to_byte))
                    .collect(),
            ),
            _ => Colouring::Uniform(DEFAULT_GREY),
        };
        parts.push(Mesh {
            positions: mesh
                .positions
                .chunks_exact(3)
                .map(|p| [p[0], p[1], p[2]])
                .collect(),
            triangles: mesh
                .indices
                .chunks_exact(3)
                .map(|t| [t[0], t[1], t[2]])
                .collect(),
            colouring,
        });
    }
    let model = Model { parts };
    model.validate().map_err(|cause| ObjError::Mesh {
        path: path.into(),
        cause,
    })?;
    Ok(model)
}

/// The texture `name` in `folder` as RGB, `None` when no texture is named or the named file
/// does not exist (the material's `Kd` is used instead).
fn load_texture(
    folder: &Path,
    name: Option<&str>,
) -> Result<Option<Arc<image::RgbImage>>, ObjError> {
    let Some(name) = name.map(str::trim).filter(|n| !n.is_empty()) else {
        return Ok(None);
    };
    let path = folder.join(name);
    if !path.is_file() {
        return Ok(None);
    }
    let image = image::open(&path).map_err(|cause| ObjError::Texture { path, cause })?;
    Ok(Some(Arc::new(image.into_rgb8())))
}

fn unit_to_byte(c: f32) -> u8 {
    (c * 255.0).round().clamp(0.0, 255.0) as u8
}

#[cfg(test)]
mod tests {
    use super::*;

    const QUAD: &str = "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n\
                        vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nusemtl red\nf 1/1 2/2 3/3 4/4\n";

    fn write(dir: &Path, name: &str, text: &[u8]) {
        std::fs::write(dir.join(name), text).unwrap();
    }

    #[test]
    fn texture_is_used_when_present_and_kd_when_missing() {
        let dir = tempfile::tempdir().unwrap();
        write(dir.path(), "q.obj", QUAD.as_bytes());
        write(
            dir.path(),
            "m.mtl",
            b"newmtl red\nKd 1 0 0\nmap_Kd tex.png\n",
        );
        // tex.png is missing: the red Kd colours the quad, which is split in two triangles.
        let model = load_obj(&dir.path().join("q.obj")).unwrap();
        assert_eq!(model.parts.len(), 1);
        assert_eq!(model.parts[0].triangles.len(), 2);
        assert!(matches!(
            model.parts[0].colouring,
            Colouring::Uniform([255, 0, 0])
        ));

        let mut tex = image::RgbImage::new(2, 2);
        tex.put_pixel(1, 0, image::Rgb([0, 0, 255])); // top right: u ≈ 1, v ≈ 1
        tex.save(dir.path().join("tex.png")).unwrap();
        let model = load_obj(&dir.path().join("q.obj")).unwrap();
        let part = &model.parts[0];
        assert!(matches!(part.colouring, Colouring::Textured { .. }));
        // Near the corner with uv (1, 1) the texture's top-right texel shows; the fan
        // triangulation puts the uv (0, 0) corner in both triangles.
        let find = |p: [f32; 3]| part.positions.iter().position(|q| *q == p).unwrap() as u32;
        let (corner, origin) = (find([1.0, 1.0, 0.0]), find([0.0; 3]));
        let (tri, t) = part
            .triangles
            .iter()
            .enumerate()
            .find(|(_, t)| t.contains(&corner))
            .unwrap();
        let mut w = [0.0; 3];
        for (slot, v) in t.iter().enumerate() {
            w[slot] = if *v == corner {
                0.9
            } else if *v == origin {
                0.1
            } else {
                0.0
            };
        }
        assert_eq!(part.colour_at(tri, w), [0, 0, 255]);
    }

    #[test]
    fn errors_name_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let missing = dir.path().join("none.obj");
        let err = load_obj(&missing).unwrap_err().to_string();
        assert!(err.starts_with(&missing.display().to_string()), "{err}");
        write(
            dir.path(),
            "bad.obj",
            b"v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 9\n",
        );
        assert!(load_obj(&dir.path().join("bad.obj")).is_err());
        write(dir.path(), "q.obj", QUAD.as_bytes());
        write(dir.path(), "m.mtl", b"newmtl red\nmap_Kd tex.png\n");
        write(dir.path(), "tex.png", b"not a png");
        let err = load_obj(&dir.path().join("q.obj")).unwrap_err().to_string();
        assert!(err.contains("tex.png: cannot read texture"), "{err}");
    }
}
