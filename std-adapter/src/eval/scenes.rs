//! `lense eval scenes DATASET`: recognition in clutter (issue 12). An agent is taught every
//! category from isolated views (`DATASET/teach/<category>/*.pcd`), then every scene
//! (`DATASET/scenes/*.pcd` with its `.json` ground truth, as `lense synth --scenes` writes
//! them, [`crate::synth::scene`]) is segmented and each segmented object recognised, as
//! `lense scene` does it (the same segmenter, the same object views at the same voxel leaf,
//! [`crate::scene::view`]).
//!
//! Each ground-truth object gets one [`Outcome`]: matched one to one with a segment at
//! IoU ≥ 0.5 ([`crate::scene::score::Overlaps`], the segmentation scorer's matching) and that
//! segment named with the object's category (**correct**), another category (**wrong**) or
//! `unknown`; or not matched, because it was split (**over**-segmented), merged with another
//! object (**under**-segmented) or otherwise **missed**. Accuracy is correct / objects; the
//! misses are split into those segmentation caused (over, under, missed) and those
//! recognition caused (wrong, unknown).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use lense_core::{AgentConfig, Point};
use serde::{Deserialize, Serialize};

use super::report::table as text_table;
use super::{EvalError, Progress};
use crate::agent::{self, ViewAgent};
use crate::io;
use crate::representation::{Context, MemberSpec};
use crate::scene::evaluate::frames_in;
use crate::scene::score::{Overlaps, mosd_truth};
use crate::scene::view::{at_density, object_view};
use crate::scene::{Frame, Params, Segmentation, Segmenter};
use crate::synth::scene::{SCENES_DIR, read_truth};

/// What became of one ground-truth object.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// Matched, and named with its category.
    Correct,
    /// Matched, named with another category.
    Wrong,
    /// Matched, answered `unknown`.
    Unknown,
    /// Not matched: split into several segments.
    Over,
    /// Not matched: merged with another object.
    Under,
    /// Not matched otherwise (not found, or too little of it in one segment).
    Missed,
}

impl Outcome {
    /// Whether segmentation caused the miss.
    pub fn segmentation_miss(self) -> bool {
        matches!(self, Outcome::Over | Outcome::Under | Outcome::Missed)
    }
}

/// One ground-truth object's result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObjectResult {
    /// Its scene.
    pub scene: String,
    /// The scene's layout (`separate`, `touching`, `stacked`).
    pub layout: String,
    /// Its id in the scene.
    pub id: u32,
    /// Its category.
    pub category: String,
    /// The segment matched to it (1-based), if any.
    pub segment: Option<u32>,
    /// The IoU of the match (0 without one).
    pub iou: f64,
    /// The label the segment was given (`None`: unknown, or no segment).
    pub predicted: Option<String>,
    /// What became of it.
    pub outcome: Outcome,
}

/// One ground-truth object's outcome: `(object, segment, IoU, predicted, outcome)`.
pub type ObjectOutcome = (u32, Option<u32>, f64, Option<String>, Outcome);

/// The outcome of every ground-truth object of one scene, given the per-point ground truth
/// (`None` unscored, 0 background, k object k), the per-point segment labels (0 none, k
/// segment k), the category of each object and the label given to each segment
/// (`names[k - 1]`, `None` = unknown). Returns `(object, segment, IoU, predicted, outcome)`.
pub fn outcomes(
    truth: &[Option<u32>],
    segments: &[u32],
    categories: &BTreeMap<u32, String>,
    names: &[Option<String>],
) -> Vec<ObjectOutcome> {
    let overlaps = Overlaps::new(truth, segments);
    let matches = overlaps.matches();
    categories
        .iter()
        .map(|(&g, category)| {
            let Some(&(_, p, iou)) = matches.iter().find(|m| m.0 == g) else {
                let outcome = if overlaps.over_segmented(g) {
                    Outcome::Over
                } else if overlaps.under_segmented(g) {
                    Outcome::Under
                } else {
                    Outcome::Missed
                };
                return (g, None, 0.0, None, outcome);
            };
            let name = names.get(p as usize - 1).cloned().flatten();
            let outcome = match &name {
                Some(n) if n == category => Outcome::Correct,
                Some(_) => Outcome::Wrong,
                None => Outcome::Unknown,
            };
            (g, Some(p), iou, name, outcome)
        })
        .collect()
}

/// Counts over a set of objects.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct Summary {
    /// Ground-truth objects.
    pub objects: usize,
    /// Named correctly.
    pub correct: usize,
    /// correct / objects.
    pub accuracy: f64,
    /// Matched to a segment.
    pub segmented: usize,
    /// correct / segmented: recognition accuracy on the objects segmentation got right.
    pub recognised_when_segmented: f64,
    /// Matched, another category.
    pub wrong: usize,
    /// Matched, unknown.
    pub unknown: usize,
    /// Over-segmented.
    pub over: usize,
    /// Under-segmented.
    pub under: usize,
    /// Otherwise not matched.
    pub missed: usize,
}

impl Summary {
    fn of<'a>(results: impl IntoIterator<Item = &'a ObjectResult>) -> Summary {
        let mut s = Summary::default();
        for r in results {
            s.objects += 1;
            match r.outcome {
                Outcome::Correct => s.correct += 1,
                Outcome::Wrong => s.wrong += 1,
                Outcome::Unknown => s.unknown += 1,
                Outcome::Over => s.over += 1,
                Outcome::Under => s.under += 1,
                Outcome::Missed => s.missed += 1,
            }
        }
        s.segmented = s.correct + s.wrong + s.unknown;
        let ratio = |a: usize, b: usize| if b == 0 { 0.0 } else { a as f64 / b as f64 };
        s.accuracy = ratio(s.correct, s.objects);
        s.recognised_when_segmented = ratio(s.correct, s.segmented);
        s
    }

    /// Misses segmentation caused.
    pub fn segmentation_misses(&self) -> usize {
        self.over + self.under + self.missed
    }

    /// Misses recognition caused.
    pub fn recognition_misses(&self) -> usize {
        self.wrong + self.unknown
    }
}

/// How to evaluate.
#[derive(Debug, Clone)]
pub struct ScenesConfig {
    /// The ensemble's members.
    pub members: Vec<MemberSpec>,
    /// The agent's settings.
    pub agent: AgentConfig,
    /// Segmentation parameters.
    pub params: Params,
    /// Voxel leaf of every object view, taught and asked (metres, 0 = every point).
    pub voxel_m: f32,
}

/// The evaluation of a scene dataset.
#[derive(Debug, Clone, Serialize)]
pub struct ScenesReport {
    /// Categories taught, with their number of teaching views.
    pub taught: Vec<(String, usize)>,
    /// Every ground-truth object, scene by scene.
    pub objects: Vec<ObjectResult>,
    /// Per layout (in order of first appearance), then `ALL`.
    pub groups: Vec<(String, Summary)>,
    /// Median per scene of segmentation plus recognition of every segment, milliseconds.
    pub median_scene_ms: f64,
    /// Segments no member could describe (too few or degenerate points), answered
    /// `unknown`.
    pub undescribed: usize,
}

fn read_dir_sorted(dir: &Path, want: impl Fn(&Path) -> bool) -> anyhow::Result<Vec<PathBuf>> {
    let mut paths: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| anyhow::anyhow!("{}: {e}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| want(p))
        .collect();
    paths.sort();
    Ok(paths)
}

/// The `.pcd`/`.ply` views of one category's teaching folder, in name order.
pub fn teaching_files(folder: &Path) -> anyhow::Result<Vec<PathBuf>> {
    read_dir_sorted(folder, |p| {
        p.extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| e.eq_ignore_ascii_case("pcd") || e.eq_ignore_ascii_case("ply"))
    })
}

/// The teaching views: one folder per category under `dir`, its `.pcd`/`.ply` views.
fn teaching_views(dir: &Path) -> anyhow::Result<Vec<(String, Vec<PathBuf>)>> {
    let folders = read_dir_sorted(dir, Path::is_dir)?;
    let mut out = Vec::new();
    for folder in folders {
        let views = teaching_files(&folder)?;
        let name = folder
            .file_name()
            .and_then(|n| n.to_str())
            .unwrap_or_default()
            .to_string();
        if !views.is_empty() {
            out.push((name, views));
        }
    }
    if out.is_empty() {
        anyhow::bail!("{}: no category folders of teaching views", dir.display());
    }
    Ok(out)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(0.0)
}

/// The label the agent gives `view` (`Ok(None)`: unknown), or why a member could not
/// describe it (a segment too small or too thin for a descriptor).
fn name_of(agent: &mut ViewAgent, view: &[Point]) -> Result<Option<String>, String> {
    let r = agent.ask(view).map_err(|e| e.to_string())?;
    Ok(r.verdict
        .label
        .and_then(|id| agent.labels().name(id))
        .map(str::to_string))
}

/// A new agent of `config`'s members taught every category folder of `dir` (its views at
/// `config.voxel_m`); returns it with each category's number of views. `progress` advances
/// once per category.
pub fn taught_agent(
    dir: &Path,
    config: &ScenesConfig,
    context: &Context,
    progress: &impl Progress,
) -> anyhow::Result<(ViewAgent, Vec<(String, usize)>)> {
    let lessons = teaching_views(dir)?;
    let mut agent = agent::new_agent(&config.members, config.agent, context)?;
    let mut taught = Vec::with_capacity(lessons.len());
    for (category, paths) in &lessons {
        let views = paths
            .iter()
            .map(|p| {
                let cloud = io::read_cloud(p)?;
                at_density(cloud.points, config.voxel_m)
                    .map_err(|e| anyhow::anyhow!("{}: {e}", p.display()))
            })
            .collect::<anyhow::Result<Vec<Vec<Point>>>>()?;
        let refs: Vec<&[Point]> = views.iter().map(Vec::as_slice).collect();
        agent
            .teach(category, &refs)
            .map_err(|e| anyhow::anyhow!("teaching `{category}`: {e}"))?;
        taught.push((category.clone(), views.len()));
        progress.advance(1);
    }
    Ok((agent, taught))
}

/// The label `agent` gives every object of `seg` (`None`: unknown), as `lense scene` asks
/// it (object views at `voxel_m`), and how many objects no member could describe (answered
/// unknown).
pub fn name_objects(
    agent: &mut ViewAgent,
    frame: &Frame,
    seg: &Segmentation,
    voxel_m: f32,
) -> anyhow::Result<(Vec<Option<String>>, usize)> {
    let mut undescribed = 0;
    let mut names = Vec::with_capacity(seg.objects.len());
    for o in &seg.objects {
        let view = object_view(frame, o, voxel_m)
            .map_err(|e| anyhow::anyhow!("object {}: {e}", o.index))?;
        names.push(name_of(agent, &view).unwrap_or_else(|_| {
            undescribed += 1;
            None
        }));
    }
    Ok((names, undescribed))
}

/// What one scene gave: the unit of a sharded scene evaluation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SceneOutcome {
    /// Its ground-truth objects' results.
    pub objects: Vec<ObjectResult>,
    /// Segmentation plus recognition of every segment, milliseconds.
    pub ms: f64,
    /// Segments no member could describe.
    pub undescribed: usize,
}

/// The scenes of `dataset/scenes` (none is an error).
pub fn scene_files(dataset: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let scenes_dir = dataset.join(SCENES_DIR);
    let scenes =
        frames_in(&scenes_dir).map_err(|e| anyhow::anyhow!("{}: {e}", scenes_dir.display()))?;
    if scenes.is_empty() {
        anyhow::bail!("{}: no .pcd scenes", scenes_dir.display());
    }
    Ok(scenes)
}

/// Segments the scene `path` with `segmenter` and asks `agent` to name every segment
/// (object views at `voxel_m`).
pub fn evaluate_scene(
    path: &Path,
    agent: &mut ViewAgent,
    segmenter: &mut Segmenter,
    voxel_m: f32,
) -> anyhow::Result<SceneOutcome> {
    let frame = Frame::read(path)?;
    let truth = read_truth(path)?;
    let labels = frame
        .labels
        .as_ref()
        .ok_or_else(|| anyhow::anyhow!("{}: no `label` field", path.display()))?;
    let start = Instant::now();
    let seg = segmenter.run(&frame);
    let (names, undescribed) = name_objects(agent, &frame, &seg, voxel_m)
        .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    let ms = start.elapsed().as_secs_f64() * 1e3;
    let gt: Vec<Option<u32>> = labels
        .iter()
        .zip(&frame.source)
        .map(|(&l, &px)| mosd_truth(l, px != u32::MAX))
        .collect();
    let categories: BTreeMap<u32, String> = truth
        .objects
        .iter()
        .filter(|o| o.points > 0)
        .map(|o| (o.id, o.category.clone()))
        .collect();
    let objects = outcomes(&gt, &seg.point_labels(&frame), &categories, &names)
        .into_iter()
        .map(|(id, segment, iou, predicted, outcome)| ObjectResult {
            scene: truth.scene.clone(),
            layout: truth.layout.name().to_string(),
            id,
            category: categories.get(&id).cloned().unwrap_or_default(),
            segment,
            iou,
            predicted,
            outcome,
        })
        .collect();
    Ok(SceneOutcome {
        objects,
        ms,
        undescribed,
    })
}

/// The report of the scenes' `outcomes` (in scene order) after teaching `taught`.
pub fn report(taught: Vec<(String, usize)>, outcomes: Vec<SceneOutcome>) -> ScenesReport {
    let times: Vec<f64> = outcomes.iter().map(|o| o.ms).collect();
    let undescribed = outcomes.iter().map(|o| o.undescribed).sum();
    let objects: Vec<ObjectResult> = outcomes.into_iter().flat_map(|o| o.objects).collect();
    let mut layouts: Vec<String> = Vec::new();
    for o in &objects {
        if !layouts.contains(&o.layout) {
            layouts.push(o.layout.clone());
        }
    }
    let mut groups: Vec<(String, Summary)> = layouts
        .into_iter()
        .map(|l| {
            let s = Summary::of(objects.iter().filter(|o| o.layout == l));
            (l, s)
        })
        .collect();
    groups.push(("ALL".into(), Summary::of(&objects)));
    ScenesReport {
        taught,
        objects,
        groups,
        median_scene_ms: median(times),
        undescribed,
    }
}

/// `eval scenes` as units ([`super::shard`]): unit k is scene k, its [`SceneOutcome`] the
/// outcome; every shard teaches the same agent first.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScenesPlan {
    /// The dataset as given.
    pub dataset: String,
    /// The ensemble's members as given.
    pub representations: String,
    /// The object views' voxel leaf, metres.
    pub voxel_m: f32,
    /// The segmentation parameters.
    pub params: Params,
    /// The categories taught, with their number of views.
    pub taught: Vec<(String, usize)>,
    /// The scenes' file stems, in order.
    pub scenes: Vec<String>,
}

impl ScenesPlan {
    /// Units of the whole evaluation: the scenes.
    pub fn units(&self) -> usize {
        self.scenes.len()
    }

    /// The report of all units' `outcomes`.
    pub fn aggregate(&self, outcomes: &super::shard::Outcomes) -> Result<ScenesReport, EvalError> {
        let all = (0..self.units())
            .map(|u| outcomes.get(u))
            .collect::<Result<_, _>>()?;
        Ok(report(self.taught.clone(), all))
    }

    /// Writes `results.json` (the settings and the report) into `dir`.
    pub fn write(&self, dir: &Path, report: &ScenesReport) -> Result<(), EvalError> {
        std::fs::create_dir_all(dir).map_err(|e| EvalError::Output {
            path: dir.to_path_buf(),
            message: e.to_string(),
        })?;
        let json = serde_json::json!({
            "dataset": self.dataset,
            "representations": self.representations,
            "voxel_m": self.voxel_m,
            "params": self.params,
            "report": report,
        });
        super::report::write_json(&dir.join("results.json"), &json)
    }
}

/// The report as a text table: one row per layout and `ALL`.
pub fn table(report: &ScenesReport) -> String {
    let rows: Vec<Vec<String>> = report
        .groups
        .iter()
        .map(|(name, s)| {
            vec![
                name.clone(),
                s.objects.to_string(),
                s.correct.to_string(),
                format!("{:.3}", s.accuracy),
                s.segmented.to_string(),
                format!("{:.3}", s.recognised_when_segmented),
                s.recognition_misses().to_string(),
                s.wrong.to_string(),
                s.unknown.to_string(),
                s.segmentation_misses().to_string(),
                s.over.to_string(),
                s.under.to_string(),
                s.missed.to_string(),
            ]
        })
        .collect();
    text_table(
        &[
            "layout",
            "objects",
            "correct",
            "accuracy",
            "segmented",
            "acc. if segmented",
            "recognition misses",
            "wrong",
            "unknown",
            "segmentation misses",
            "over",
            "under",
            "missed",
        ],
        &rows,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Hand-worked: objects 1, 2, 3 (a mug, a can, a bowl; 4 points each), 2 background
    /// points. Segment 1 = object 1 (IoU 1) named `mug`: correct. Segments 2 and 3 are the
    /// two halves of object 2, IoU 2/4 = 0.5 each, accepted; of equal IoUs the matching
    /// takes the higher segment number first (as the scorer sorts), so object 2 is matched
    /// to segment 3, named `bowl`: wrong. Object 3 lies in segment 4 with both background
    /// points (IoU 4/6), named nothing: unknown.
    #[test]
    fn hand_worked_outcomes() {
        let t = Some;
        let truth = [
            t(1),
            t(1),
            t(1),
            t(1),
            t(2),
            t(2),
            t(2),
            t(2),
            t(3),
            t(3),
            t(3),
            t(3),
            t(0),
            t(0),
        ];
        let segments = [1, 1, 1, 1, 2, 2, 3, 3, 4, 4, 4, 4, 4, 4];
        let categories: BTreeMap<u32, String> = [(1, "mug"), (2, "can"), (3, "bowl")]
            .map(|(k, v)| (k, v.to_string()))
            .into();
        let names = [
            Some("mug".into()),
            Some("can".into()),
            Some("bowl".into()),
            None,
        ];
        let got = outcomes(&truth, &segments, &categories, &names);
        assert_eq!(
            got,
            vec![
                (1, Some(1), 1.0, Some("mug".into()), Outcome::Correct),
                (2, Some(3), 0.5, Some("bowl".into()), Outcome::Wrong),
                (3, Some(4), 4.0 / 6.0, None, Outcome::Unknown),
            ]
        );
        // Objects 1 and 2 in one segment named `mug`, object 3 in none. Segment 1 has IoU
        // 4/8 = 0.5 with both; the higher object number is taken first, so object 2 is
        // matched (named `mug`: wrong) and object 1, wholly inside an under-segmenting
        // segment, is under-segmented; object 3 is missed.
        let segments = [1, 1, 1, 1, 1, 1, 1, 1, 0, 0, 0, 0, 0, 0];
        let got = outcomes(&truth, &segments, &categories, &names[..1]);
        assert_eq!(got[0], (1, None, 0.0, None, Outcome::Under));
        assert_eq!(
            got[1],
            (2, Some(1), 0.5, Some("mug".into()), Outcome::Wrong)
        );
        assert_eq!(got[2], (3, None, 0.0, None, Outcome::Missed));
        let results: Vec<ObjectResult> = got
            .into_iter()
            .map(|(id, segment, iou, predicted, outcome)| ObjectResult {
                scene: "s".into(),
                layout: "touching".into(),
                id,
                category: categories[&id].clone(),
                segment,
                iou,
                predicted,
                outcome,
            })
            .collect();
        let s = Summary::of(&results);
        assert_eq!((s.objects, s.correct, s.segmented), (3, 0, 1));
        assert_eq!((s.segmentation_misses(), s.recognition_misses()), (2, 1));
        assert_eq!((s.under, s.missed, s.wrong), (1, 1, 1));
        assert_eq!((s.accuracy, s.recognised_when_segmented), (0.0, 0.0));
    }

    #[test]
    fn over_segmented_objects_are_segmentation_misses() {
        // Object 1 (6 points) split into three segments of 2: no IoU reaches 0.5.
        let truth = [Some(1); 6];
        let segments = [1, 1, 2, 2, 3, 3];
        let categories: BTreeMap<u32, String> = [(1, "cup".to_string())].into();
        let got = outcomes(&truth, &segments, &categories, &[None, None, None]);
        assert_eq!(got, vec![(1, None, 0.0, None, Outcome::Over)]);
        assert!(Outcome::Over.segmentation_miss() && !Outcome::Wrong.segmentation_miss());
    }
}
