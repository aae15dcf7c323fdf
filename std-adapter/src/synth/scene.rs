//! Synthetic tabletop scenes (issue 12): several objects of the procedural [`library`] on a
//! table, seen by the virtual Kinect ([`camera`], [`noise`]) as organized 640 × 480 frames
//! with per-point ground truth, so recognition in clutter can be measured
//! (`lense eval scenes`, `SCENES.md`).
//!
//! * **Layouts.** Scene `s` is [`Layout::Separate`] (objects at least [`GAP_M`] apart),
//!   [`Layout::Touching`] (its first two objects' footprints in contact, side by side as the
//!   camera sees them) or [`Layout::Stacked`] (its second object standing on the first, a
//!   cereal box lying flat or a can), cycling with `s`; the other objects of a scene are
//!   placed apart.
//! * **Ground truth.** The frame's `label` field uses the mOSD convention
//!   (`../shared/datasets/scenes/README.md`): 0 where the sensor measured nothing (NaN point),
//!   1 on the table, `10·k` on object `k`, so `lense eval segmentation` scores these frames as
//!   it scores mOSD. A sidecar `<scene>.json` ([`SceneTruth`]) names each object's category,
//!   instance, support (`null` = the table), the objects it touches and its visible points.
//! * **Teaching views.** [`teaching_view`] renders one object alone on the table in the same
//!   way and keeps its ground-truth points (camera frame, viewpoint at the origin, like an
//!   object segmented from a frame): the isolated views `lense eval scenes` teaches from.
//! * **Determinism.** Every scene and teaching view draws from its own generator, seeded by
//!   [`SceneConfig::seed`] and its place, so the files do not depend on the thread count.
//!
//! Plate and cutlery are not in [`SCENE_CATEGORIES`]: lying on a table they rise less than
//! 2.5 cm, and what shows above the segmenter's 8 mm `min_height` is a rim or a handle, not
//! the object.

use std::f32::consts::{FRAC_PI_2, TAU};
use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};
use rand::RngExt;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::camera::Intrinsics;
use super::library::{self, InstanceRng, Recipe};
use super::mesh::{Mesh, Model};
use super::noise::add_kinect_noise;
use super::raster::ZBuffer;
use super::shapes::cuboid;
use super::{SynthError, place_rng};
use crate::eval::Progress;
use crate::io::PointCloud;
use crate::scene::Frame;

/// The library categories scenes draw from by default (see the module docs for the others).
pub const SCENE_CATEGORIES: [&str; 10] = [
    "can",
    "bottle",
    "mug",
    "bowl",
    "cereal_box",
    "ball",
    "cup",
    "cone",
    "banana",
    "apple",
];

/// Smallest gap between the footprints of objects placed apart, metres.
pub const GAP_M: f32 = 0.03;

/// Ground-truth label of the table's points (mOSD: 1–9 is the support).
pub const TABLE_LABEL: u32 = 1;

/// The mOSD label of object `id` (1-based).
pub fn object_label(id: u32) -> u32 {
    10 * id
}

/// Half-widths of the table area objects are placed in (x across the image, y away from
/// the camera), metres, around the point the camera looks at.
const AREA: [f32; 2] = [0.28, 0.2];

/// Where the generator's streams start: scenes at 0, teaching views above this.
const TEACH_PLACES: u64 = 1 << 40;

/// What to render.
#[derive(Debug, Clone)]
pub struct SceneConfig {
    /// Number of scenes.
    pub scenes: usize,
    /// Fewest and most objects per scene.
    pub objects: (usize, usize),
    /// Library category names to draw objects from.
    pub categories: Vec<String>,
    /// Isolated teaching views per category.
    pub teach_views: usize,
    /// Seed of everything random.
    pub seed: u64,
    /// Add Kinect depth noise.
    pub noise: bool,
    /// The camera.
    pub camera: Intrinsics,
}

impl Default for SceneConfig {
    /// 30 scenes of 3–5 objects of [`SCENE_CATEGORIES`], 5 teaching views per category,
    /// seed 0, Kinect noise.
    fn default() -> Self {
        SceneConfig {
            scenes: 30,
            objects: (3, 5),
            categories: SCENE_CATEGORIES.iter().map(|c| c.to_string()).collect(),
            teach_views: 5,
            seed: 0,
            noise: true,
            camera: Intrinsics::KINECT,
        }
    }
}

impl SceneConfig {
    /// The recipes of the configured categories, after checking the configuration.
    fn recipes(&self) -> Result<Vec<(&str, Recipe)>, SynthError> {
        let (lo, hi) = self.objects;
        if lo == 0 || lo > hi || hi > 12 {
            return Err(SynthError::Config(format!(
                "objects per scene {lo}..{hi}: need 1 <= min <= max <= 12"
            )));
        }
        if self.categories.is_empty() {
            return Err(SynthError::Config(
                "no categories to draw objects from".into(),
            ));
        }
        self.categories
            .iter()
            .map(|name| {
                library::CATEGORIES
                    .iter()
                    .find(|(n, _)| n == name)
                    .map(|&(n, r)| (n, r))
                    .ok_or_else(|| {
                        SynthError::Config(format!(
                            "unknown category `{name}` (the library has {})",
                            library::CATEGORIES.map(|c| c.0).join(", ")
                        ))
                    })
            })
            .collect()
    }
}

/// How a scene's objects are arranged.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Layout {
    /// Every object at least [`GAP_M`] from the others.
    Separate,
    /// The first two objects touch.
    Touching,
    /// The second object stands on the first.
    Stacked,
}

impl Layout {
    /// The layout of scene `index`.
    pub fn of_scene(index: usize) -> Layout {
        [Layout::Separate, Layout::Touching, Layout::Stacked][index % 3]
    }

    /// Its name in the sidecar and the evaluation's tables.
    pub fn name(self) -> &'static str {
        match self {
            Layout::Separate => "separate",
            Layout::Touching => "touching",
            Layout::Stacked => "stacked",
        }
    }
}

/// The ground truth of one object of a scene.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObjectTruth {
    /// Its id, 1-based; its points carry label [`object_label`]`(id)`.
    pub id: u32,
    /// Its points' label in the frame.
    pub label: u32,
    /// Its category.
    pub category: String,
    /// The object it stands on (`None`: the table).
    pub support: Option<u32>,
    /// The objects whose footprints it touches.
    pub touching: Vec<u32>,
    /// Its points in the frame (visible and measured).
    pub points: usize,
    /// Centre of its bounding box in table coordinates (x right, y away, z up), metres.
    pub centre: [f32; 3],
    /// Size of its axis-aligned bounding box in table coordinates, metres.
    pub size: [f32; 3],
}

/// The sidecar of a scene frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SceneTruth {
    /// The frame's file stem.
    pub scene: String,
    /// Its layout.
    pub layout: Layout,
    /// Camera position in table coordinates, metres (it looks at the table origin).
    pub camera: [f32; 3],
    /// The objects, by id.
    pub objects: Vec<ObjectTruth>,
}

/// A rendered scene: the organized frame (its `labels` are the per-pixel ground truth) and
/// the sidecar.
#[derive(Debug, Clone)]
pub struct RenderedScene {
    /// The frame, with the mOSD `label` of every pixel in `labels`.
    pub frame: Frame,
    /// The ground truth.
    pub truth: SceneTruth,
}

/// An object placed on the table: its mesh parts in table coordinates.
#[derive(Debug, Clone)]
struct Placed {
    category: String,
    parts: Vec<Mesh>,
    lo: [f32; 3],
    hi: [f32; 3],
    support: Option<u32>,
    touching: Vec<u32>,
}

impl Placed {
    /// `model` turned by `rotation`, then moved so its footprint is centred on `xy` and its
    /// bottom at height `z`.
    fn new(category: &str, model: &Model, rotation: Rotation3<f32>, xy: [f32; 2], z: f32) -> Self {
        let turned: Vec<Mesh> = model
            .parts
            .iter()
            .map(|m| Mesh {
                positions: m
                    .positions
                    .iter()
                    .map(|p| (rotation * Vector3::new(p[0], p[1], p[2])).into())
                    .collect(),
                triangles: m.triangles.clone(),
                colouring: m.colouring.clone(),
            })
            .collect();
        let (lo, hi) = Model {
            parts: turned.clone(),
        }
        .bounds();
        let shift = [
            xy[0] - 0.5 * (lo[0] + hi[0]),
            xy[1] - 0.5 * (lo[1] + hi[1]),
            z - lo[2],
        ];
        let parts = turned
            .into_iter()
            .map(|mut m| {
                for p in &mut m.positions {
                    (0..3).for_each(|k| p[k] += shift[k]);
                }
                m
            })
            .collect();
        Placed {
            category: category.to_string(),
            parts,
            lo: [0, 1, 2].map(|k| lo[k] + shift[k]),
            hi: [0, 1, 2].map(|k| hi[k] + shift[k]),
            support: None,
            touching: Vec::new(),
        }
    }

    /// Whether the footprints of `self` and `other` are closer than `gap`.
    fn crowds(&self, other: &Placed, gap: f32) -> bool {
        (0..2).all(|k| self.lo[k] < other.hi[k] + gap && other.lo[k] < self.hi[k] + gap)
    }

    fn inside_area(&self) -> bool {
        (0..2).all(|k| self.lo[k] >= -AREA[k] && self.hi[k] <= AREA[k])
    }
}

fn uniform(rng: &mut InstanceRng, lo: f32, hi: f32) -> f32 {
    lo + (hi - lo) * rng.random::<f32>()
}

fn yaw(rng: &mut InstanceRng) -> Rotation3<f32> {
    Rotation3::from_axis_angle(&Vector3::z_axis(), TAU * rng.random::<f32>())
}

/// A new instance of a random category of `recipes`.
fn draw(rng: &mut InstanceRng, recipes: &[(&str, Recipe)]) -> (String, Model) {
    let (name, recipe) = recipes[rng.random_range(0..recipes.len())];
    (name.to_string(), recipe(rng))
}

/// Places `model` at random in the area, apart from `placed`; `None` after 200 tries.
fn place_apart(
    rng: &mut InstanceRng,
    category: &str,
    model: &Model,
    placed: &[Placed],
) -> Option<Placed> {
    (0..200).find_map(|_| {
        let xy = [
            uniform(rng, -AREA[0], AREA[0]),
            uniform(rng, -AREA[1], AREA[1]),
        ];
        let p = Placed::new(category, model, yaw(rng), xy, 0.0);
        (p.inside_area() && !placed.iter().any(|q| p.crowds(q, GAP_M))).then_some(p)
    })
}

/// A touching pair: `a` placed apart from nothing, `b` against its right side (+x), their
/// footprints overlapping along y.
fn touching_pair(
    rng: &mut InstanceRng,
    a: (&str, &Model),
    b: (&str, &Model),
) -> Option<[Placed; 2]> {
    (0..200).find_map(|_| {
        let first = place_apart(rng, a.0, a.1, &[])?;
        let turn = yaw(rng);
        let probe = Placed::new(b.0, b.1, turn, [0.0, 0.0], 0.0);
        let half = [0, 1].map(|k| 0.5 * (probe.hi[k] - probe.lo[k]));
        let y_room = 0.5 * (first.hi[1] - first.lo[1]);
        let y = 0.5 * (first.lo[1] + first.hi[1]) + uniform(rng, -0.5, 0.5) * y_room;
        let mut second = Placed::new(b.0, b.1, turn, [first.hi[0] + half[0], y], 0.0);
        if !second.inside_area() {
            return None;
        }
        let mut first = first;
        first.touching.push(2);
        second.touching.push(1);
        Some([first, second])
    })
}

/// A stacked pair: a flat-topped base (a cereal box lying on its largest face, or a can)
/// and `top` standing on its top face, its footprint centre within the base's.
fn stacked_pair(
    rng: &mut InstanceRng,
    recipes: &[(&str, Recipe)],
    top: (&str, &Model),
) -> Option<[Placed; 2]> {
    let bases: Vec<&(&str, Recipe)> = recipes
        .iter()
        .filter(|(n, _)| matches!(*n, "cereal_box" | "can"))
        .collect();
    let &&(name, recipe) = bases.get(rng.random_range(0..bases.len().max(1)))?;
    let model = recipe(rng);
    let lie = if name == "cereal_box" {
        Rotation3::from_axis_angle(&Vector3::x_axis(), FRAC_PI_2)
    } else {
        Rotation3::identity()
    };
    (0..200).find_map(|_| {
        let xy = [
            uniform(rng, -AREA[0], AREA[0]),
            uniform(rng, -AREA[1], AREA[1]),
        ];
        let base = Placed::new(name, &model, yaw(rng) * lie, xy, 0.0);
        if !base.inside_area() {
            return None;
        }
        let at = [0, 1].map(|k| {
            let (lo, hi) = (base.lo[k], base.hi[k]);
            0.5 * (lo + hi) + uniform(rng, -0.2, 0.2) * (hi - lo)
        });
        let mut upper = Placed::new(top.0, top.1, yaw(rng), at, base.hi[2]);
        upper.support = Some(1);
        Some([base, upper])
    })
}

/// The objects of one scene, ids in order (1-based).
fn arrange(
    rng: &mut InstanceRng,
    layout: Layout,
    count: usize,
    recipes: &[(&str, Recipe)],
) -> Vec<Placed> {
    let mut placed: Vec<Placed> = Vec::with_capacity(count);
    if count >= 2 {
        let (ca, ma) = draw(rng, recipes);
        let (cb, mb) = draw(rng, recipes);
        let pair = match layout {
            Layout::Separate => None,
            Layout::Touching => touching_pair(rng, (&ca, &ma), (&cb, &mb)),
            Layout::Stacked => stacked_pair(rng, recipes, (&cb, &mb)),
        };
        match pair {
            Some(pair) => placed.extend(pair),
            None => {
                for (c, m) in [(ca, ma), (cb, mb)] {
                    if let Some(p) = place_apart(rng, &c, &m, &placed) {
                        placed.push(p);
                    }
                }
            }
        }
    }
    while placed.len() < count {
        let (c, m) = draw(rng, recipes);
        match place_apart(rng, &c, &m, &placed) {
            Some(p) => placed.push(p),
            None => break,
        }
    }
    placed
}

/// The table → camera pose of a camera at `eye` (table coordinates) looking at the table
/// origin: camera x right, y down, z forward (PCL's frame).
fn look_at(eye: Vector3<f32>) -> Isometry3<f32> {
    let forward = (-eye).normalize();
    let right = forward.cross(&Vector3::z()).normalize();
    let down = forward.cross(&right);
    // Rows: the camera axes in table coordinates.
    let rotation = Rotation3::from_matrix_unchecked(Matrix3::from_rows(&[
        right.transpose(),
        down.transpose(),
        forward.transpose(),
    ]));
    let q = UnitQuaternion::from_rotation_matrix(&rotation);
    Isometry3::from_parts(Translation3::from(-(q * eye)), q)
}

/// A camera 0.8–1.1 m from the table origin, 35°–55° above the table.
fn draw_camera(rng: &mut InstanceRng) -> Vector3<f32> {
    let distance = uniform(rng, 0.8, 1.1);
    let elevation = uniform(rng, 35.0, 55.0).to_radians();
    Vector3::new(0.0, -distance * elevation.cos(), distance * elevation.sin())
}

/// Renders `objects` on the table seen from `eye`: the organized frame (camera coordinates,
/// NaN where nothing was measured) with its per-pixel labels, and each object's point count.
fn render(
    camera: &Intrinsics,
    eye: Vector3<f32>,
    objects: &[Placed],
    rng: Option<&mut InstanceRng>,
) -> (Frame, Vec<usize>) {
    let table = cuboid([0.0, 0.5, -0.01], [2.4, 3.0, 0.02], [150, 112, 74]);
    // Part → label: the table, then each object's parts.
    let mut parts = vec![table];
    let mut owner = vec![TABLE_LABEL];
    for (k, o) in objects.iter().enumerate() {
        parts.extend(o.parts.iter().cloned());
        owner.extend(std::iter::repeat_n(
            object_label(k as u32 + 1),
            o.parts.len(),
        ));
    }
    let model = Model { parts };
    let pose = look_at(eye);
    let mut buffer = ZBuffer::new(*camera);
    buffer.draw(&model, &pose);
    let mut depth = buffer.depth().to_vec();
    if let Some(rng) = rng {
        add_kinect_noise(&mut depth, rng);
    }
    let colours = buffer.shade(&model);
    let n = camera.pixel_count();
    let width = camera.width as usize;
    let mut frame = Frame {
        width,
        height: camera.height as usize,
        points: vec![[f32::NAN; 3]; n],
        colours: vec![[0; 3]; n],
        focal: camera.fx,
        source: vec![u32::MAX; n],
        labels: Some(vec![0; n]),
    };
    let mut counts = vec![0; objects.len()];
    let labels = frame.labels.get_or_insert_with(Vec::new);
    for (i, ((z, hit), colour)) in depth.iter().zip(buffer.hits()).zip(colours).enumerate() {
        let (Some(hit), Some(colour)) = (hit, colour) else {
            continue;
        };
        if !camera.measures(*z) {
            continue;
        }
        let label = owner.get(hit.part as usize).copied().unwrap_or(0);
        if let (Some(p), Some(c), Some(l), Some(s)) = (
            frame.points.get_mut(i),
            frame.colours.get_mut(i),
            labels.get_mut(i),
            frame.source.get_mut(i),
        ) {
            *p = camera.back_project((i % width) as f32, (i / width) as f32, *z);
            *c = colour;
            *l = label;
            *s = i as u32;
        }
        if let Some(count) = (label / 10)
            .checked_sub(1)
            .and_then(|k| counts.get_mut(k as usize))
        {
            *count += 1;
        }
    }
    (frame, counts)
}

/// The file stem of scene `index`.
pub fn scene_name(index: usize) -> String {
    format!("scene_{index:03}")
}

/// Renders scene `index` of `config`.
pub fn render_scene(config: &SceneConfig, index: usize) -> Result<RenderedScene, SynthError> {
    let recipes = config.recipes()?;
    let mut rng = place_rng(config.seed, index as u64);
    let eye = draw_camera(&mut rng);
    let (lo, hi) = config.objects;
    let count = rng.random_range(lo..=hi);
    let layout = Layout::of_scene(index);
    let objects = arrange(&mut rng, layout, count, &recipes);
    let (frame, counts) = render(
        &config.camera,
        eye,
        &objects,
        config.noise.then_some(&mut rng),
    );
    let truth = SceneTruth {
        scene: scene_name(index),
        layout,
        camera: eye.into(),
        objects: objects
            .iter()
            .zip(counts)
            .enumerate()
            .map(|(k, (o, points))| ObjectTruth {
                id: k as u32 + 1,
                label: object_label(k as u32 + 1),
                category: o.category.clone(),
                support: o.support,
                touching: o.touching.clone(),
                points,
                centre: [0, 1, 2].map(|j| 0.5 * (o.lo[j] + o.hi[j])),
                size: [0, 1, 2].map(|j| o.hi[j] - o.lo[j]),
            })
            .collect(),
    };
    Ok(RenderedScene { frame, truth })
}

/// Teaching view `view` of category `category` (an index into `config.categories`): one
/// new instance alone on the table, its ground-truth points in camera coordinates
/// (viewpoint at the origin). Empty if the object happens to be out of sight.
pub fn teaching_view(
    config: &SceneConfig,
    category: usize,
    view: usize,
) -> Result<PointCloud, SynthError> {
    let recipes = config.recipes()?;
    let &(name, recipe) = recipes
        .get(category)
        .ok_or_else(|| SynthError::Config(format!("no category {category}")))?;
    let place = TEACH_PLACES | ((category as u64) << 20) | view as u64;
    let mut rng = place_rng(config.seed, place);
    let eye = draw_camera(&mut rng);
    let model = recipe(&mut rng);
    let object = place_apart(&mut rng, name, &model, &[])
        .into_iter()
        .collect::<Vec<_>>();
    let (frame, _) = render(
        &config.camera,
        eye,
        &object,
        config.noise.then_some(&mut rng),
    );
    let labels = frame.labels.unwrap_or_default();
    let points = frame
        .points
        .iter()
        .zip(&frame.colours)
        .zip(labels)
        .filter(|&(_, l)| l == object_label(1))
        .map(|((p, c), _)| lense_core::Point::xyz_rgb(p[0], p[1], p[2], c[0], c[1], c[2]))
        .collect();
    Ok(PointCloud {
        points,
        ..PointCloud::default()
    })
}

/// The folder of scene frames and sidecars in a scene dataset.
pub const SCENES_DIR: &str = "scenes";
/// The folder of teaching views (one folder per category, like `lense synth`'s views).
pub const TEACH_DIR: &str = "teach";

fn write_file(path: &Path, bytes: &[u8]) -> Result<(), SynthError> {
    std::fs::write(path, bytes).map_err(|cause| SynthError::Io {
        path: path.to_path_buf(),
        cause,
    })
}

fn create_dir(path: &Path) -> Result<(), SynthError> {
    std::fs::create_dir_all(path).map_err(|cause| SynthError::Io {
        path: path.to_path_buf(),
        cause,
    })
}

/// Writes `<out>/scenes/scene_NNN.pcd` (organized binary PCD `x y z rgb label`) with its
/// `scene_NNN.json`, and `<out>/teach/<category>/<category>_<k>.pcd`; `progress` advances
/// once per scene and per teaching view. Returns (scenes, teaching views) written.
pub fn generate_scenes_to_dir(
    config: &SceneConfig,
    out: &Path,
    progress: &impl Progress,
) -> Result<(usize, usize), SynthError> {
    if config.scenes == 0 && config.teach_views == 0 {
        return Err(SynthError::Config(
            "no scenes and no teaching views asked for".into(),
        ));
    }
    let recipes = config.recipes()?;
    let scenes_dir = out.join(SCENES_DIR);
    create_dir(&scenes_dir)?;
    progress.start((config.scenes + recipes.len() * config.teach_views) as u64);
    (0..config.scenes).into_par_iter().try_for_each(|index| {
        let scene = render_scene(config, index)?;
        let name = scene_name(index);
        let pcd: PathBuf = scenes_dir.join(format!("{name}.pcd"));
        let bytes = scene
            .frame
            .to_pcd_bytes(scene.frame.labels.as_deref())
            .map_err(|e| SynthError::Config(e.to_string()))?;
        write_file(&pcd, &bytes)?;
        let json = serde_json::to_string_pretty(&scene.truth)
            .map_err(|e| SynthError::Config(e.to_string()))?;
        write_file(&scenes_dir.join(format!("{name}.json")), json.as_bytes())?;
        progress.advance(1);
        Ok::<_, SynthError>(())
    })?;
    let jobs: Vec<(usize, usize)> = (0..recipes.len())
        .flat_map(|c| (0..config.teach_views).map(move |v| (c, v)))
        .collect();
    jobs.par_iter().try_for_each(|&(c, v)| {
        let name = recipes.get(c).map_or("", |r| r.0);
        let folder = out.join(TEACH_DIR).join(name);
        create_dir(&folder)?;
        let cloud = teaching_view(config, c, v)?;
        crate::io::pcd::write(
            &folder.join(format!("{name}_{v}.pcd")),
            &cloud,
            crate::io::pcd::Encoding::Binary,
        )?;
        progress.advance(1);
        Ok::<_, SynthError>(())
    })?;
    Ok((config.scenes, jobs.len()))
}

/// Reads a scene's sidecar (`<frame stem>.json` beside the frame).
pub fn read_truth(frame: &Path) -> Result<SceneTruth, SynthError> {
    let path = frame.with_extension("json");
    let text = std::fs::read_to_string(&path).map_err(|cause| SynthError::Io {
        path: path.clone(),
        cause,
    })?;
    serde_json::from_str(&text).map_err(|e| {
        SynthError::Config(format!("{}: not a scene ground truth: {e}", path.display()))
    })
}

/// A camera-frame point in table coordinates, for a camera at `eye`.
#[cfg(test)]
fn to_table(eye: [f32; 3], p: [f32; 3]) -> [f32; 3] {
    let q = look_at(Vector3::from(eye)).inverse_transform_point(&nalgebra::Point3::from(p));
    [q.x, q.y, q.z]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eval::NoProgress;

    fn small(scenes: usize) -> SceneConfig {
        SceneConfig {
            scenes,
            teach_views: 1,
            ..SceneConfig::default()
        }
    }

    #[test]
    fn every_object_point_carries_its_id_and_lies_in_its_box() {
        // One scene of each layout.
        let config = small(3);
        for index in 0..3 {
            let scene = render_scene(&config, index).unwrap();
            let frame = &scene.frame;
            let labels = frame.labels.as_ref().unwrap();
            assert_eq!((frame.width, frame.height), (640, 480));
            assert_eq!(frame.points.len(), 640 * 480);
            assert!(scene.truth.objects.len() >= 2, "{:?}", scene.truth);
            for (i, (p, &l)) in frame.points.iter().zip(labels).enumerate() {
                // NaN exactly where nothing was measured, label 0 there only.
                assert_eq!(p[0].is_nan(), l == 0, "pixel {i}");
                assert_eq!(frame.source[i] == u32::MAX, l == 0);
                if l >= 10 {
                    let o = &scene.truth.objects[(l / 10 - 1) as usize];
                    assert_eq!(o.label, l);
                    let q = to_table(scene.truth.camera, *p);
                    for k in 0..3 {
                        // Kinect noise moves points a few mm along the ray.
                        let slack = 0.02;
                        assert!(
                            (q[k] - o.centre[k]).abs() <= 0.5 * o.size[k] + slack,
                            "scene {index} pixel {i} of object {} at {q:?}, box {:?} {:?}",
                            o.id,
                            o.centre,
                            o.size
                        );
                    }
                } else if l == TABLE_LABEL {
                    assert!(to_table(scene.truth.camera, *p)[2].abs() < 0.03);
                }
            }
            for o in &scene.truth.objects {
                let counted = labels.iter().filter(|&&l| l == o.label).count();
                assert_eq!(counted, o.points, "scene {index} object {}", o.id);
                assert!(config.categories.contains(&o.category));
            }
        }
    }

    #[test]
    fn layouts_have_touching_and_stacked_objects() {
        let config = small(3);
        let touching = render_scene(&config, 1).unwrap().truth;
        assert_eq!(touching.layout, Layout::Touching);
        let [a, b] = [&touching.objects[0], &touching.objects[1]];
        assert_eq!(
            (a.touching.as_slice(), b.touching.as_slice()),
            (&[2][..], &[1][..])
        );
        // Side by side along x, in contact, overlapping along y.
        let gap = (b.centre[0] - 0.5 * b.size[0]) - (a.centre[0] + 0.5 * a.size[0]);
        assert!(gap.abs() < 1e-4, "gap {gap}");
        assert!((a.centre[1] - b.centre[1]).abs() < 0.5 * (a.size[1] + b.size[1]));
        let stacked = render_scene(&config, 2).unwrap().truth;
        assert_eq!(stacked.layout, Layout::Stacked);
        let [base, top] = [&stacked.objects[0], &stacked.objects[1]];
        assert!(matches!(base.category.as_str(), "cereal_box" | "can"));
        assert_eq!((base.support, top.support), (None, Some(1)));
        let base_top = base.centre[2] + 0.5 * base.size[2];
        assert!((top.centre[2] - 0.5 * top.size[2] - base_top).abs() < 1e-4);
        assert!(top.points > 0 && base.points > 0);
        let separate = render_scene(&config, 0).unwrap().truth;
        assert!(
            separate
                .objects
                .iter()
                .all(|o| o.support.is_none() && o.touching.is_empty())
        );
    }

    #[test]
    fn files_are_deterministic_and_read_back_with_their_truth() {
        let config = SceneConfig {
            categories: vec!["can".into(), "cereal_box".into()],
            ..small(3)
        };
        let write = |threads| {
            let dir = tempfile::tempdir().unwrap();
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let counts = pool
                .install(|| generate_scenes_to_dir(&config, dir.path(), &NoProgress))
                .unwrap();
            assert_eq!(counts, (3, 2));
            dir
        };
        let (a, b) = (write(1), write(2));
        for file in [
            "scenes/scene_000.pcd",
            "scenes/scene_002.json",
            "teach/can/can_0.pcd",
            "teach/cereal_box/cereal_box_0.pcd",
        ] {
            let (x, y) = (
                std::fs::read(a.path().join(file)).unwrap(),
                std::fs::read(b.path().join(file)).unwrap(),
            );
            assert!(x == y, "{file} differs between runs");
        }
        let path = a.path().join("scenes/scene_001.pcd");
        let frame = Frame::read(&path).unwrap();
        let again = render_scene(&config, 1).unwrap();
        assert_eq!(frame.labels, again.frame.labels);
        assert_eq!(read_truth(&path).unwrap(), again.truth);
        let view = crate::io::read_cloud(&a.path().join("teach/can/can_0.pcd")).unwrap();
        assert!(view.points.len() > 300, "{}", view.points.len());
        // Camera coordinates: in front of the camera, within the Kinect's range.
        assert!(view.points.iter().all(|p| (0.4..=3.0).contains(&p.z)));
    }

    #[test]
    fn the_segmenter_finds_the_objects_of_a_separate_scene() {
        let scene = render_scene(&small(1), 0).unwrap();
        let seg = crate::scene::segment(&scene.frame, &crate::scene::Params::default()).unwrap();
        let plane = seg.plane.expect("the table");
        // The camera's height above the table.
        assert!(
            (plane.offset - scene.truth.camera[2]).abs() < 0.02,
            "{plane:?}"
        );
        let visible = scene
            .truth
            .objects
            .iter()
            .filter(|o| o.points > 500)
            .count();
        assert!(
            seg.objects.len() >= visible,
            "{} < {visible}",
            seg.objects.len()
        );
    }

    #[test]
    fn bad_configurations_are_refused() {
        for config in [
            SceneConfig {
                objects: (0, 3),
                ..small(1)
            },
            SceneConfig {
                objects: (4, 3),
                ..small(1)
            },
            SceneConfig {
                categories: vec!["spaceship".into()],
                ..small(1)
            },
            SceneConfig {
                categories: vec![],
                ..small(1)
            },
        ] {
            assert!(matches!(
                render_scene(&config, 0),
                Err(SynthError::Config(_))
            ));
        }
    }
}
