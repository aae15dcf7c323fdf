//! `lense eval segmentation`: a folder of frames with per-point ground truth, segmented and
//! scored scene by scene, summarised per scene group and over the set.

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::frame::Frame;
use super::score::{SceneScore, Summary, mosd_truth, score_scene, summarize};
use super::segment::{Params, segment};
use crate::eval::{EvalError, shard::Outcomes};

/// The mOSD learn split's scene groups (`../shared/datasets/scenes/README.md`): scene index
/// ranges and names.
pub const MOSD_LEARN_GROUPS: [(u32, u32, &str); 4] = [
    (0, 16, "boxes"),
    (17, 24, "stacked"),
    (25, 32, "occluded"),
    (33, 44, "cylindric"),
];

/// The group of a scene file called e.g. `learn20.pcd` (its number in the mOSD learn
/// ranges), or `"all"` for a name without a number.
pub fn group_of(name: &str) -> &'static str {
    let digits: String = name.chars().filter(char::is_ascii_digit).collect();
    match digits.parse::<u32>() {
        Ok(k) => MOSD_LEARN_GROUPS
            .iter()
            .find(|(lo, hi, _)| (*lo..=*hi).contains(&k))
            .map_or("other", |g| g.2),
        Err(_) => "other",
    }
}

/// One scene's result.
#[derive(Debug, Clone, Serialize)]
pub struct SceneResult {
    /// File stem.
    pub scene: String,
    /// Scene group.
    pub group: &'static str,
    /// Scores.
    #[serde(flatten)]
    pub score: SceneScore,
    /// Segmentation time, milliseconds (one thread, excluding file reading).
    pub ms: f64,
}

/// The evaluation of a folder.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// Per scene, in order of scene number.
    pub scenes: Vec<SceneResult>,
    /// Per group (in group order), then `ALL`.
    pub groups: Vec<(String, Summary)>,
}

/// The `.pcd` frames of `dir`, ordered by the number in their names (then by name).
pub fn frames_in(dir: &Path) -> std::io::Result<Vec<PathBuf>> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.extension()
                .and_then(|e| e.to_str())
                .is_some_and(|e| e.eq_ignore_ascii_case("pcd"))
        })
        .collect();
    let key = |p: &PathBuf| {
        let name = p
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or_default()
            .to_string();
        let digits: String = name.chars().filter(char::is_ascii_digit).collect();
        (digits.parse::<u64>().unwrap_or(u64::MAX), name)
    };
    files.sort_by_key(key);
    Ok(files)
}

/// One scene segmented and scored: the unit of a sharded segmentation evaluation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SceneOutcome {
    /// File stem.
    pub scene: String,
    /// Scores.
    pub score: SceneScore,
    /// Segmentation time, milliseconds.
    pub ms: f64,
}

/// Segments and scores the frame `path` (it must carry a `label` field); its outcome and
/// per-point labels.
pub fn evaluate_scene(path: &Path, params: &Params) -> anyhow::Result<(SceneOutcome, Vec<u32>)> {
    let frame = Frame::read(path)?;
    let Some(labels) = &frame.labels else {
        anyhow::bail!("{}: no `label` field to score against", path.display());
    };
    let start = Instant::now();
    let seg = segment(&frame, params)?;
    let ms = start.elapsed().as_secs_f64() * 1e3;
    let truth: Vec<Option<u32>> = labels
        .iter()
        .zip(&frame.source)
        .map(|(&l, &px)| mosd_truth(l, px != u32::MAX))
        .collect();
    let predicted = seg.point_labels(&frame);
    let score = score_scene(&truth, &predicted);
    let scene = path
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or_default()
        .to_string();
    Ok((SceneOutcome { scene, score, ms }, predicted))
}

/// The report of the scenes' outcomes (in scene order): per scene, per group and `ALL`.
pub fn report(outcomes: Vec<SceneOutcome>) -> Report {
    let scenes: Vec<SceneResult> = outcomes
        .into_iter()
        .map(|o| SceneResult {
            group: group_of(&o.scene),
            scene: o.scene,
            score: o.score,
            ms: o.ms,
        })
        .collect();
    let mut groups = Vec::new();
    let names: Vec<&str> = MOSD_LEARN_GROUPS
        .iter()
        .map(|g| g.2)
        .chain(["other"])
        .collect();
    for name in names {
        let rows: Vec<&SceneScore> = scenes
            .iter()
            .filter(|s| s.group == name)
            .map(|s| &s.score)
            .collect();
        if !rows.is_empty() {
            groups.push((name.to_string(), summarize(rows)));
        }
    }
    groups.push((
        "ALL".to_string(),
        summarize(scenes.iter().map(|s| &s.score)),
    ));
    Report { scenes, groups }
}

/// The frames of `dir` ([`frames_in`]); none is an error.
pub fn frames(dir: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let files = frames_in(dir).map_err(|e| anyhow::anyhow!("{}: {e}", dir.display()))?;
    if files.is_empty() {
        anyhow::bail!("{}: no .pcd frames", dir.display());
    }
    Ok(files)
}

/// `eval segmentation` as units ([`crate::eval::shard`]): unit k is scene k (in
/// [`frames_in`] order), its [`SceneOutcome`] the outcome.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SegmentationPlan {
    /// The segmentation parameters.
    pub params: Params,
    /// The scenes' file stems, in order.
    pub scenes: Vec<String>,
}

impl SegmentationPlan {
    /// Units of the whole evaluation: the scenes.
    pub fn units(&self) -> usize {
        self.scenes.len()
    }

    /// The report of all units' `outcomes`.
    pub fn aggregate(&self, outcomes: &Outcomes) -> Result<Report, EvalError> {
        let all = (0..self.units())
            .map(|u| outcomes.get(u))
            .collect::<Result<_, _>>()?;
        Ok(report(all))
    }

    /// Writes `results.json` (the parameters and the report) into `dir`.
    pub fn write(&self, dir: &Path, report: &Report) -> Result<(), EvalError> {
        std::fs::create_dir_all(dir).map_err(|e| EvalError::Output {
            path: dir.to_path_buf(),
            message: e.to_string(),
        })?;
        let json = serde_json::json!({ "params": self.params, "report": report });
        crate::eval::report::write_json(&dir.join("results.json"), &json)
    }
}

/// The report as a Markdown table: one row per group and `ALL`, the peer's columns.
pub fn table(report: &Report) -> String {
    let mut t = String::from(
        "| group | scenes | GT obj | pred | P | R | F1 | mIoU | over | under | median ms |\n\
         |---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    for (name, s) in &report.groups {
        let mut ms: Vec<f64> = report
            .scenes
            .iter()
            .filter(|r| name == "ALL" || r.group == name)
            .map(|r| r.ms)
            .collect();
        ms.sort_by(f64::total_cmp);
        let median = ms.get(ms.len() / 2).copied().unwrap_or(0.0);
        t.push_str(&format!(
            "| {name} | {} | {} | {} | {:.3} | {:.3} | {:.3} | {:.3} | {} | {} | {median:.1} |\n",
            s.scenes, s.n_gt, s.n_pred, s.precision, s.recall, s.f1, s.miou, s.over, s.under
        ));
    }
    t
}
