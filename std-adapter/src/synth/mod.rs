//! `lense synth`: the built-in synthetic RGB-D dataset (issue 3, after the paper's §4.1
//! synthetic household-object set). A virtual Kinect ([`camera`]) watches each object move
//! along a rose trajectory ([`trajectory`]); every view is rasterised with hidden surfaces
//! removed ([`raster`]), optionally given Kinect depth noise ([`noise`]) and back-projected
//! into a coloured point cloud in the object's frame ([`view`]). Objects come from the
//! procedural [`library`] or from the user's OBJ meshes ([`obj`]), one folder per category.
//!
//! Everything is deterministic from [`SynthConfig::seed`]: every object draws its shape,
//! colours, starting orientation and noise from its own generator, seeded by the config's
//! seed and the object's place, so the parallel order does not matter.

pub mod camera;
pub mod library;
pub mod mesh;
pub mod meshes;
pub mod noise;
pub mod obj;
pub mod preview;
pub mod raster;
pub mod scene;
pub mod shapes;
pub mod trajectory;
pub mod view;

use std::path::{Path, PathBuf};

use indicatif::ProgressBar;
use rand::{RngExt, SeedableRng};
use rayon::prelude::*;

use self::camera::Intrinsics;
use self::library::{InstanceRng, Recipe};
use self::mesh::Model;
use self::trajectory::RoseTrajectory;
use self::view::Renderer;
use crate::io::PointCloud;

pub use self::meshes::{load_model, mesh_library};

/// Where a category's instances come from.
#[derive(Debug, Clone)]
pub enum InstanceSource {
    /// Drawn from a procedural recipe, as many as asked for.
    Procedural(Recipe),
    /// One instance per mesh file (OBJ or PLY, see [`load_model`]), in this order.
    Meshes(Vec<PathBuf>),
}

/// One category of objects to render.
#[derive(Debug, Clone)]
pub struct CategorySpec {
    /// Category name: the folder and file prefix of its views.
    pub name: String,
    /// Its instances.
    pub source: InstanceSource,
}

/// The built-in procedural household-object library ([`library::CATEGORIES`]).
pub fn procedural_library() -> Vec<CategorySpec> {
    library::CATEGORIES
        .iter()
        .map(|&(name, recipe)| CategorySpec {
            name: name.to_owned(),
            source: InstanceSource::Procedural(recipe),
        })
        .collect()
}

/// What to generate.
#[derive(Debug, Clone)]
pub struct SynthConfig {
    /// The categories to draw from.
    pub library: Vec<CategorySpec>,
    /// Use the first this many categories of the library (`None`: all).
    pub categories: Option<usize>,
    /// Instances per category (mesh categories have at most one per file).
    pub instances: usize,
    /// Views per instance along the trajectory (the paper recorded 300).
    pub views: usize,
    /// Seed of everything random.
    pub seed: u64,
    /// Add Kinect depth noise.
    pub noise: bool,
    /// The camera.
    pub camera: Intrinsics,
    /// The path the objects travel.
    pub trajectory: RoseTrajectory,
}

impl Default for SynthConfig {
    /// The whole procedural library, 3 instances × 20 views each, seed 0, with noise.
    fn default() -> Self {
        SynthConfig {
            library: procedural_library(),
            categories: None,
            instances: 3,
            views: 20,
            seed: 0,
            noise: true,
            camera: Intrinsics::KINECT,
            trajectory: RoseTrajectory::default(),
        }
    }
}

/// One generated view.
#[derive(Debug, Clone)]
pub struct SynthView {
    /// Its category.
    pub category: String,
    /// Its instance, `<category>_<k>`.
    pub instance: String,
    /// Its index along the instance's trajectory.
    pub view: usize,
    /// The points in the object's frame, viewpoint = camera position.
    pub cloud: PointCloud,
}

/// Generation failed; each variant names the file or setting at fault.
#[derive(Debug, thiserror::Error)]
pub enum SynthError {
    /// A folder or file could not be read or written.
    #[error("{}: {cause}", path.display())]
    Io {
        /// The path.
        path: PathBuf,
        /// What the OS said.
        cause: std::io::Error,
    },
    /// A mesh folder has no category sub-folder with a mesh file.
    #[error("{}: no category folders with .obj or .ply meshes", path.display())]
    NoMeshes {
        /// The folder.
        path: PathBuf,
    },
    /// An OBJ mesh could not be loaded.
    #[error(transparent)]
    Obj(#[from] obj::ObjError),
    /// A PLY mesh is inconsistent.
    #[error("{}: {cause}", path.display())]
    Mesh {
        /// The mesh file.
        path: PathBuf,
        /// What is wrong.
        cause: mesh::MeshError,
    },
    /// A mesh file is neither OBJ nor PLY.
    #[error("{}: unknown mesh format (expected .obj or .ply)", path.display())]
    MeshFormat {
        /// The file.
        path: PathBuf,
    },
    /// A procedural recipe produced an invalid mesh (a bug in the library).
    #[error("procedural {category}: {cause}")]
    Recipe {
        /// The category.
        category: String,
        /// What is wrong.
        cause: mesh::MeshError,
    },
    /// A preview image could not be written.
    #[error("{}: cannot write image: {cause}", path.display())]
    Image {
        /// The image file.
        path: PathBuf,
        /// What the encoder said.
        cause: image::ImageError,
    },
    /// A view could not be written, or a PLY mesh read.
    #[error(transparent)]
    File(#[from] crate::io::IoError),
    /// The configuration asks for nothing or for something impossible.
    #[error("invalid synth configuration: {0}")]
    Config(String),
}

/// The generator of whatever sits at `place` (an object, a scene, a teaching view): the seed
/// mixed with the place (SplitMix64's odd constant spreads nearby places far apart), so the
/// result does not depend on the order things are generated in.
fn place_rng(seed: u64, place: u64) -> InstanceRng {
    InstanceRng::seed_from_u64(seed ^ place.wrapping_add(1).wrapping_mul(0x9E37_79B9_7F4A_7C15))
}

/// One object to render: a category's instance.
#[derive(Debug, Clone)]
struct Job<'a> {
    category: &'a CategorySpec,
    category_index: usize,
    instance_index: usize,
}

impl Job<'_> {
    fn instance_name(&self) -> String {
        format!("{}_{}", self.category.name, self.instance_index)
    }

    /// The object's own generator ([`place_rng`] of its category and instance).
    fn rng(&self, seed: u64) -> InstanceRng {
        place_rng(
            seed,
            ((self.category_index as u64) << 32) | self.instance_index as u64,
        )
    }

    fn model(&self, rng: &mut InstanceRng) -> Result<Model, SynthError> {
        match &self.category.source {
            InstanceSource::Procedural(recipe) => {
                let model = recipe(rng);
                model.validate().map_err(|cause| SynthError::Recipe {
                    category: self.category.name.clone(),
                    cause,
                })?;
                Ok(model)
            }
            InstanceSource::Meshes(files) => {
                let path = files.get(self.instance_index).ok_or_else(|| {
                    SynthError::Config(format!(
                        "{} has no instance {}",
                        self.category.name, self.instance_index
                    ))
                })?;
                load_model(path)
            }
        }
    }
}

fn jobs(config: &SynthConfig) -> Result<Vec<Job<'_>>, SynthError> {
    if config.views == 0 || config.instances == 0 {
        return Err(SynthError::Config(
            "views and instances must be at least 1".into(),
        ));
    }
    let count = config.categories.unwrap_or(config.library.len());
    if count == 0 || count > config.library.len() {
        return Err(SynthError::Config(format!(
            "{count} categories asked for, the library has {}",
            config.library.len()
        )));
    }
    let mut jobs = Vec::new();
    for (category_index, category) in config.library.iter().take(count).enumerate() {
        let available = match &category.source {
            InstanceSource::Procedural(_) => config.instances,
            InstanceSource::Meshes(files) => files.len().min(config.instances),
        };
        jobs.extend((0..available).map(|instance_index| Job {
            category,
            category_index,
            instance_index,
        }));
    }
    Ok(jobs)
}

/// Renders every view of one object, handing each to `sink` in trajectory order.
fn render_object(
    config: &SynthConfig,
    job: &Job<'_>,
    mut sink: impl FnMut(usize, PointCloud, &Renderer, &Model) -> Result<(), SynthError>,
) -> Result<(), SynthError> {
    let mut rng = job.rng(config.seed);
    let model = job.model(&mut rng)?;
    let (lo, hi) = model.bounds();
    let anchor = [0, 1, 2].map(|k| 0.5 * (lo[k] + hi[k]));
    let yaw = std::f32::consts::TAU * rng.random::<f32>();
    let mut renderer = Renderer::new(config.camera);
    for view in 0..config.views {
        let t = view as f32 / config.views as f32;
        let pose = config.trajectory.pose(t, anchor, yaw);
        let cloud = renderer.render(&model, &pose, config.noise.then_some(&mut rng));
        sink(view, cloud, &renderer, &model)?;
    }
    Ok(())
}

/// Generates every view in memory, in category, instance, view order.
pub fn generate(config: &SynthConfig) -> Result<Vec<SynthView>, SynthError> {
    let per_object: Vec<Vec<SynthView>> = jobs(config)?
        .par_iter()
        .map(|job| {
            let mut views = Vec::with_capacity(config.views);
            render_object(config, job, |view, cloud, _, _| {
                let (category, instance) = (job.category.name.clone(), job.instance_name());
                views.push(SynthView {
                    category,
                    instance,
                    view,
                    cloud,
                });
                Ok(())
            })?;
            Ok(views)
        })
        .collect::<Result<_, SynthError>>()?;
    Ok(per_object.into_iter().flatten().collect())
}

/// The manifest written beside the views: one line per view naming its file, category,
/// instance and view index.
pub const MANIFEST: &str = "synth_views.csv";

/// Generates the dataset into `out` in the category-folder layout
/// `<out>/<cat>/<cat>_<i>.pcd` (binary PCD, `i` = instance × views + view) and writes the
/// [`MANIFEST`]. Returns the number of views written.
pub fn generate_to_dir(config: &SynthConfig, out: &Path) -> Result<usize, SynthError> {
    generate_to_dir_with_progress(config, out, &ProgressBar::hidden())
}

/// [`generate_to_dir`], advancing `progress` by one per finished object.
pub fn generate_to_dir_with_progress(
    config: &SynthConfig,
    out: &Path,
    progress: &ProgressBar,
) -> Result<usize, SynthError> {
    let jobs = jobs(config)?;
    progress.set_length(jobs.len() as u64);
    let rows: Vec<Vec<String>> = jobs
        .par_iter()
        .map(|job| {
            let name = &job.category.name;
            let folder = out.join(name);
            std::fs::create_dir_all(&folder).map_err(|cause| SynthError::Io {
                path: folder.clone(),
                cause,
            })?;
            let mut rows = Vec::with_capacity(config.views);
            render_object(config, job, |view, cloud, _, _| {
                let file = format!("{name}_{}.pcd", job.instance_index * config.views + view);
                crate::io::pcd::write(
                    &folder.join(&file),
                    &cloud,
                    crate::io::pcd::Encoding::Binary,
                )?;
                rows.push(format!(
                    "{name}/{file},{name},{},{view}",
                    job.instance_name()
                ));
                Ok(())
            })?;
            progress.inc(1);
            Ok(rows)
        })
        .collect::<Result<_, SynthError>>()?;
    let mut manifest = String::from("file,category,instance,view\n");
    for row in rows.iter().flatten() {
        manifest.push_str(row);
        manifest.push('\n');
    }
    let path = out.join(MANIFEST);
    std::fs::write(&path, manifest).map_err(|cause| SynthError::Io { path, cause })?;
    progress.finish();
    Ok(rows.iter().map(Vec::len).sum())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tiny() -> SynthConfig {
        SynthConfig {
            categories: Some(2),
            instances: 2,
            views: 3,
            ..SynthConfig::default()
        }
    }

    #[test]
    fn thread_count_does_not_change_the_views() {
        let run = |threads| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| generate(&tiny())).unwrap()
        };
        let (one, two) = (run(1), run(2));
        assert_eq!(one.len(), 12);
        for (a, b) in one.iter().zip(&two) {
            assert_eq!((&a.instance, a.view), (&b.instance, b.view));
            assert_eq!(a.cloud, b.cloud);
        }
        // Instances of a category differ from each other.
        assert_ne!(one[0].cloud.points.len(), one[3].cloud.points.len());
    }

    #[test]
    fn impossible_configurations_are_refused() {
        for config in [
            SynthConfig { views: 0, ..tiny() },
            SynthConfig {
                instances: 0,
                ..tiny()
            },
            SynthConfig {
                categories: Some(0),
                ..tiny()
            },
            SynthConfig {
                categories: Some(15),
                ..tiny()
            },
        ] {
            let err = generate(&config).unwrap_err();
            assert!(matches!(err, SynthError::Config(_)), "{err}");
        }
    }

    #[test]
    fn mesh_categories_have_at_most_one_instance_per_file() {
        let library = vec![CategorySpec {
            name: "m".into(),
            source: InstanceSource::Meshes(vec!["a.obj".into(), "b.obj".into()]),
        }];
        let config = SynthConfig {
            library,
            categories: None,
            instances: 5,
            ..tiny()
        };
        let jobs = jobs(&config).unwrap();
        assert_eq!(
            jobs.iter().map(|j| j.instance_name()).collect::<Vec<_>>(),
            ["m_0", "m_1"]
        );
        // The files do not exist: loading names the path.
        let err = generate(&config).unwrap_err().to_string();
        assert!(
            err.starts_with("a.obj: ") || err.starts_with("b.obj: "),
            "{err}"
        );
    }
}
