//! User meshes (issue 3): a folder with one sub-folder per category, each holding OBJ (with
//! MTL and PNG textures, [`super::obj`]) or PLY (vertex colours, [`crate::io::ply`]) files,
//! one instance per file.

use std::ffi::OsStr;
use std::path::{Path, PathBuf};

use super::mesh::{Colouring, DEFAULT_GREY, Mesh, Model};
use super::{CategorySpec, InstanceSource, SynthError, obj};

/// The categories of a mesh folder: every sub-folder holding `.obj` or `.ply` files (searched
/// recursively, sorted by path) is a category named after the sub-folder, each file an
/// instance. The YCB folder `../shared/meshes/ycb/` gives ten one-instance categories.
pub fn mesh_library(dir: &Path) -> Result<Vec<CategorySpec>, SynthError> {
    let io = |cause| SynthError::Io {
        path: dir.into(),
        cause,
    };
    let mut folders: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(io)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_dir())
        .collect();
    folders.sort();
    let mut categories = Vec::new();
    for folder in folders {
        let mut files = Vec::new();
        collect_meshes(&folder, &mut files)?;
        files.sort();
        let name = folder.file_name().map(|n| n.to_string_lossy().into_owned());
        if let (Some(name), false) = (name, files.is_empty()) {
            categories.push(CategorySpec {
                name,
                source: InstanceSource::Meshes(files),
            });
        }
    }
    if categories.is_empty() {
        return Err(SynthError::NoMeshes { path: dir.into() });
    }
    Ok(categories)
}

fn collect_meshes(dir: &Path, out: &mut Vec<PathBuf>) -> Result<(), SynthError> {
    let entries = std::fs::read_dir(dir).map_err(|cause| SynthError::Io {
        path: dir.into(),
        cause,
    })?;
    for path in entries.filter_map(|e| e.ok().map(|e| e.path())) {
        if path.is_dir() {
            collect_meshes(&path, out)?;
        } else if path.extension().is_some_and(is_mesh_extension) {
            out.push(path);
        }
    }
    Ok(())
}

fn is_mesh_extension(e: &OsStr) -> bool {
    e.eq_ignore_ascii_case("obj") || e.eq_ignore_ascii_case("ply")
}

/// Loads a mesh file by extension: OBJ through [`obj::load_obj`], PLY through
/// [`crate::io::ply::read_mesh`] (vertex colours if present, else mid grey).
pub fn load_model(path: &Path) -> Result<Model, SynthError> {
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase());
    match ext.as_deref() {
        Some("obj") => Ok(obj::load_obj(path)?),
        Some("ply") => {
            let ply = crate::io::ply::read_mesh(path)?;
            let colouring = ply
                .colors
                .map_or(Colouring::Uniform(DEFAULT_GREY), Colouring::PerVertex);
            let model = Model {
                parts: vec![Mesh {
                    positions: ply.vertices,
                    triangles: ply.faces,
                    colouring,
                }],
            };
            model.validate().map_err(|cause| SynthError::Mesh {
                path: path.into(),
                cause,
            })?;
            Ok(model)
        }
        _ => Err(SynthError::MeshFormat { path: path.into() }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const PLY: &str = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n\
                       property float y\nproperty float z\nproperty uchar red\n\
                       property uchar green\nproperty uchar blue\nelement face 1\n\
                       property list uchar int vertex_indices\nend_header\n\
                       0 0 0 255 0 0\n1 0 0 0 255 0\n0 1 0 0 0 255\n3 0 1 2\n";

    #[test]
    fn folders_become_categories_of_obj_and_ply_instances() {
        let dir = tempfile::tempdir().unwrap();
        for (folder, file) in [
            ("b_cat", "one.ply"),
            ("b_cat/nested", "two.obj"),
            ("a_cat", "x.ply"),
        ] {
            std::fs::create_dir_all(dir.path().join(folder)).unwrap();
            std::fs::write(dir.path().join(folder).join(file), PLY).unwrap();
        }
        std::fs::create_dir_all(dir.path().join("empty")).unwrap();
        std::fs::write(dir.path().join("a_cat/notes.txt"), "ignored").unwrap();
        let library = mesh_library(dir.path()).unwrap();
        let names: Vec<_> = library.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(names, ["a_cat", "b_cat"]);
        let InstanceSource::Meshes(files) = &library[1].source else {
            panic!("not meshes")
        };
        assert_eq!(files.len(), 2);

        let model = load_model(&dir.path().join("b_cat/one.ply")).unwrap();
        assert_eq!(model.parts[0].triangles, vec![[0, 1, 2]]);
        assert_eq!(model.parts[0].colour_at(0, [0.0, 1.0, 0.0]), [0, 255, 0]);
    }

    #[test]
    fn errors_name_the_path() {
        let dir = tempfile::tempdir().unwrap();
        let err = mesh_library(dir.path()).unwrap_err().to_string();
        assert!(err.contains("no category folders"), "{err}");
        let err = load_model(&dir.path().join("m.stl"))
            .unwrap_err()
            .to_string();
        assert!(
            err.ends_with("m.stl: unknown mesh format (expected .obj or .ply)"),
            "{err}"
        );
        std::fs::write(dir.path().join("bad.ply"), "ply\nnonsense\n").unwrap();
        let err = load_model(&dir.path().join("bad.ply"))
            .unwrap_err()
            .to_string();
        assert!(err.contains("bad.ply"), "{err}");
    }
}
