//! `lense eval merge`: partial results of the shards of one evaluation ([`super::shard`])
//! checked to belong together — the same command, settings, dataset, seed and lense
//! version, every shard of `0..N` exactly once — and aggregated into the report a single
//! run writes. A single run goes through the same [`merge`], with its one shard.

use super::{
    EvalError,
    offline_plan::OfflinePlan,
    open_ended::{MethodRuns, OpenEndedPlan},
    open_set::{self, OpenSetPlan, OpenSetResult},
    plot::PlotFormat,
    report::{self, OfflineReport, Provenance},
    scenes::{self, ScenesPlan, ScenesReport},
    shard::{Header, Outcomes, Partial, Shard},
};
use crate::scene::evaluate::{self as segmentation, SegmentationPlan};
use serde::de::DeserializeOwned;
use std::path::{Path, PathBuf};

/// Why partial results do not merge; every variant names the file at fault.
#[derive(Debug, thiserror::Error)]
pub enum MergeError {
    /// Nothing to merge.
    #[error("no partial results given")]
    Nothing,
    /// A file could not be read or is not a partial result.
    #[error("{path}: {message}")]
    Unreadable {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        message: String,
    },
    /// Two partial results are of different evaluations.
    #[error("{path}: {what} from {first}'s, so they are not shards of one evaluation")]
    Mismatch {
        /// The file that differs.
        path: PathBuf,
        /// What differs (`the seed differs`, ...).
        what: &'static str,
        /// The file it was compared with.
        first: PathBuf,
    },
    /// The same shard given twice.
    #[error("{path}: shard {shard} is also in {other}")]
    Duplicate {
        /// The second file.
        path: PathBuf,
        /// The shard.
        shard: Shard,
        /// The first file with it.
        other: PathBuf,
    },
    /// Shards missing from the set.
    #[error("{first}: shards {missing} of {count} are missing")]
    Missing {
        /// The indices missing, comma-separated.
        missing: String,
        /// The shard count.
        count: usize,
        /// A file of the set, for orientation.
        first: PathBuf,
    },
    /// A shard lacks units it should hold, or the aggregation failed.
    #[error("{path}: {error}")]
    Outcomes {
        /// The file (the first of the set when no single one is at fault).
        path: PathBuf,
        /// What went wrong.
        error: EvalError,
    },
}

/// What an evaluation reports, whichever command it was.
#[derive(Debug, Clone)]
pub enum Report {
    /// `eval offline`.
    Offline(OfflineReport),
    /// `eval open-ended`.
    OpenEnded {
        /// What was run.
        plan: OpenEndedPlan,
        /// Per method, its runs.
        results: Vec<MethodRuns>,
        /// How it was made.
        provenance: Provenance,
        /// The plots' files.
        plots: PlotFormat,
    },
    /// `eval segmentation`.
    Segmentation {
        /// What was run.
        plan: SegmentationPlan,
        /// Per scene and group.
        report: segmentation::Report,
    },
    /// `eval scenes`.
    Scenes {
        /// What was run.
        plan: ScenesPlan,
        /// Every object's outcome and the summaries.
        report: ScenesReport,
    },
    /// `eval open-set`.
    OpenSet {
        /// What was run.
        plan: OpenSetPlan,
        /// Per method, its figures.
        results: Vec<OpenSetResult>,
        /// How it was made.
        provenance: Provenance,
        /// The plots' files.
        plots: PlotFormat,
    },
}

impl Report {
    /// The summary tables the command prints.
    pub fn tables(&self) -> String {
        match self {
            Report::Offline(r) => r.tables(),
            Report::OpenEnded { results, .. } => report::open_ended_table(results),
            Report::OpenSet { results, .. } => format!(
                "{}\n{}",
                open_set::table(results),
                open_set::category_table(results)
            ),
            Report::Segmentation { report, .. } => format!("{}\n", segmentation::table(report)),
            Report::Scenes { report, .. } => scenes::table(report),
        }
    }

    /// Writes `results.json`, the CSV files and the plots into `dir`.
    pub fn write(&self, dir: &Path) -> Result<(), EvalError> {
        match self {
            Report::Offline(r) => r.write(dir),
            Report::OpenEnded {
                plan,
                results,
                provenance,
                plots,
            } => report::write_open_ended(
                dir,
                &plan.categories,
                results,
                &plan.config,
                *plots,
                provenance,
            ),
            Report::Segmentation { plan, report } => plan.write(dir, report),
            Report::Scenes { plan, report } => plan.write(dir, report),
            Report::OpenSet {
                plan,
                results,
                provenance,
                plots,
            } => open_set::write(
                dir,
                &plan.categories,
                results,
                &plan.config,
                *plots,
                provenance,
            ),
        }
    }
}

/// How long one shard took.
#[derive(Debug, Clone, PartialEq)]
pub struct ShardTime {
    /// Its partial result.
    pub file: PathBuf,
    /// Which shard.
    pub shard: Shard,
    /// Its wall seconds.
    pub seconds: f64,
}

/// The merged evaluation.
#[derive(Debug, Clone)]
pub struct Merged {
    /// The report, as a single run gives it.
    pub report: Report,
    /// Each shard's wall time, in shard order.
    pub shards: Vec<ShardTime>,
}

impl Merged {
    /// The shards' wall seconds added.
    pub fn total_seconds(&self) -> f64 {
        self.shards.iter().map(|s| s.seconds).sum()
    }
}

/// The partial result a sharded run wrote: `path/results.json`, or `path` itself when it
/// is a file.
pub fn read(path: &Path) -> Result<(PathBuf, Partial), MergeError> {
    let file = if path.is_dir() {
        path.join("results.json")
    } else {
        path.to_path_buf()
    };
    let unreadable = |message: String| MergeError::Unreadable {
        path: file.clone(),
        message,
    };
    let text = std::fs::read_to_string(&file).map_err(|e| unreadable(e.to_string()))?;
    let value: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| unreadable(format!("not JSON: {e}")))?;
    if value.get("partial").is_none() {
        return Err(unreadable(
            "not a partial result (no `partial` header): write shards with `--shard I/N --out DIR`"
                .into(),
        ));
    }
    let partial = serde_json::from_value(value)
        .map_err(|e| unreadable(format!("malformed partial result: {e}")))?;
    Ok((file, partial))
}

/// Checks `partials` (file, partial result) are all shards of one evaluation and aggregates
/// them.
pub fn merge(partials: Vec<(PathBuf, Partial)>) -> Result<Merged, MergeError> {
    let (first_file, first) = partials.first().ok_or(MergeError::Nothing)?;
    let first_file = first_file.clone();
    let head = first.partial.clone();
    let count = head.shard.count;
    let mut seen: Vec<Option<PathBuf>> = vec![None; count];
    let mut shards = Vec::new();
    let mut outcomes = Vec::new();
    let mut headers: Vec<(Shard, Header)> = Vec::new();
    for (file, partial) in partials {
        let h = &partial.partial;
        let mismatch = |what| MergeError::Mismatch {
            path: file.clone(),
            what,
            first: first_file.clone(),
        };
        let checks: [(&'static str, bool); 7] = [
            ("the command differs", h.evaluation == head.evaluation),
            (
                "the dataset differs",
                h.provenance.dataset == head.provenance.dataset,
            ),
            (
                "the seed differs",
                h.provenance.seed == head.provenance.seed,
            ),
            ("the settings differ", h.settings == head.settings),
            (
                "the shard count differs",
                h.shard.count == count && h.units == head.units,
            ),
            (
                "the lense version differs",
                h.provenance.lense_version == head.provenance.lense_version,
            ),
            ("the plot format differs", h.plots == head.plots),
        ];
        if let Some((what, _)) = checks.iter().find(|(_, same)| !same) {
            return Err(mismatch(what));
        }
        let index = h.shard.index;
        match seen.get_mut(index) {
            Some(Some(other)) => {
                return Err(MergeError::Duplicate {
                    path: file.clone(),
                    shard: h.shard,
                    other: other.clone(),
                });
            }
            Some(slot) => *slot = Some(file.clone()),
            None => {
                return Err(MergeError::Unreadable {
                    path: file.clone(),
                    message: format!("shard {} is out of range", h.shard),
                });
            }
        }
        if let Some(unit) = partial
            .outcomes
            .iter()
            .map(|(u, _)| *u)
            .find(|&u| !h.shard.owns(u) || u >= h.units)
        {
            return Err(MergeError::Unreadable {
                path: file.clone(),
                message: format!("unit {unit} does not belong to shard {}", h.shard),
            });
        }
        let expected = (0..h.units).filter(|&u| h.shard.owns(u)).count();
        if partial.outcomes.len() != expected {
            return Err(MergeError::Unreadable {
                path: file.clone(),
                message: format!(
                    "{} outcomes where shard {} has {expected} units",
                    partial.outcomes.len(),
                    h.shard
                ),
            });
        }
        shards.push(ShardTime {
            file: file.clone(),
            shard: h.shard,
            seconds: h.seconds,
        });
        headers.push((h.shard, h.clone()));
        outcomes.extend(partial.outcomes);
    }
    let missing: Vec<String> = seen
        .iter()
        .enumerate()
        .filter(|(_, s)| s.is_none())
        .map(|(i, _)| i.to_string())
        .collect();
    if !missing.is_empty() {
        return Err(MergeError::Missing {
            missing: missing.join(", "),
            count,
            first: first_file,
        });
    }
    shards.sort_by_key(|s| s.shard);
    headers.sort_by_key(|(s, _)| *s);
    // The merged result says it was made by shard 0's command line.
    let head = headers.swap_remove(0).1;
    let outcomes = Outcomes::new(head.units, outcomes).map_err(|unit| MergeError::Outcomes {
        path: first_file.clone(),
        error: EvalError::Data(format!("no outcome of unit {unit}")),
    })?;
    let report = aggregate(&head, &outcomes).map_err(|error| MergeError::Outcomes {
        path: first_file,
        error,
    })?;
    Ok(Merged { report, shards })
}

fn plan<T: DeserializeOwned>(header: &Header) -> Result<T, EvalError> {
    T::deserialize(&header.settings).map_err(|e| {
        EvalError::Data(format!(
            "the settings of `{}` are malformed: {e}",
            header.evaluation
        ))
    })
}

/// The report of the evaluation `header` describes from all its units' `outcomes`.
pub fn aggregate(header: &Header, outcomes: &Outcomes) -> Result<Report, EvalError> {
    let provenance = header.provenance.clone();
    let plots = header.plots;
    match header.evaluation.as_str() {
        "offline" => {
            let plan: OfflinePlan = plan(header)?;
            Ok(Report::Offline(
                plan.aggregate(outcomes, provenance, plots)?,
            ))
        }
        "open-ended" => {
            let plan: OpenEndedPlan = plan(header)?;
            let results = plan.aggregate(outcomes)?;
            Ok(Report::OpenEnded {
                plan,
                results,
                provenance,
                plots,
            })
        }
        "open-set" => {
            let plan: OpenSetPlan = plan(header)?;
            let results = plan.aggregate(outcomes)?;
            Ok(Report::OpenSet {
                plan,
                results,
                provenance,
                plots,
            })
        }
        "segmentation" => {
            let plan: SegmentationPlan = plan(header)?;
            let report = plan.aggregate(outcomes)?;
            Ok(Report::Segmentation { plan, report })
        }
        "scenes" => {
            let plan: ScenesPlan = plan(header)?;
            let report = plan.aggregate(outcomes)?;
            Ok(Report::Scenes { plan, report })
        }
        other => Err(EvalError::Data(format!(
            "unknown evaluation `{other}` (lense merges offline, open-ended, open-set, \
             segmentation and scenes)"
        ))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eval::{
        method::Method, open_ended::OpenEndedConfig, open_set::OpenSetConfig, shard,
    };

    fn methods(names: &[&str]) -> Vec<Method> {
        names.iter().map(|m| m.parse().unwrap()).collect()
    }

    /// The plans' `settings` in a shard's header, byte for byte as `lense eval open-ended
    /// --shard` and `lense eval open-set --shard` wrote them when each command had a plan type
    /// of its own: shards written then still read, and still merge with shards written now.
    #[test]
    fn plans_serialise_as_shards_written_before() {
        let categories: Vec<String> = ["bottle", "bowl", "can", "mug"].map(String::from).into();
        let open_ended = OpenEndedPlan::new(
            OpenEndedConfig {
                tau: 0.7,
                lab_window: true,
                runs: 3,
                seed: 5,
                ..OpenEndedConfig::default()
            },
            categories.clone(),
            &methods(&["good", "ensemble:esf+good"]),
        );
        let open_set = OpenSetPlan::new(
            OpenSetConfig {
                known: 1,
                teach_views: 2,
                runs: 4,
                seed: 9,
            },
            categories,
            &methods(&[
                "good:motyka:3:auto",
                "ensemble:esf:motyka:3:auto+good:motyka:3:auto",
            ]),
        );
        let open_ended_before = r#"{"config":{"tau":0.7,"window":3,"lab_window":true,"patience":100,"teach_views":3,"runs":3,"seed":5},"categories":["bottle","bowl","can","mug"],"methods":["good:motyka:3","ensemble:esf:motyka:3+good:motyka:3"]}"#;
        let open_set_before = r#"{"config":{"known":1,"teach_views":2,"runs":4,"seed":9},"categories":["bottle","bowl","can","mug"],"methods":["good:motyka:3:auto","ensemble:esf:motyka:3:auto+good:motyka:3:auto"]}"#;
        let text = |settings: Result<serde_json::Value, EvalError>| {
            serde_json::to_string(&settings.unwrap()).unwrap()
        };
        assert_eq!(text(shard::settings(&open_ended)), open_ended_before);
        assert_eq!(text(shard::settings(&open_set)), open_set_before);
        let read = |text: &str| serde_json::from_str::<serde_json::Value>(text).unwrap();
        let header = |evaluation: &str, settings: &str| Header {
            evaluation: evaluation.into(),
            settings: read(settings),
            provenance: Provenance::default(),
            plots: PlotFormat::default(),
            units: 0,
            shard: Shard::WHOLE,
            seconds: 0.0,
        };
        let header_oe = header("open-ended", open_ended_before);
        assert_eq!(plan::<OpenEndedPlan>(&header_oe).unwrap(), open_ended);
        let header_os = header("open-set", open_set_before);
        assert_eq!(plan::<OpenSetPlan>(&header_os).unwrap(), open_set);
    }
}
