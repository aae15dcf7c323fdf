//! Results for people and for scripts: aligned text tables, and an output folder with
//! `results.json`, CSV files and plots ([`super::plot`]).
//!
//! Every `results.json` describes itself ([`Provenance`]): lense's version, the command line,
//! the dataset (path, categories, views, a sha256 of the views' contents) and the seed; the
//! methods in the order given, the category names, and for the offline evaluation each
//! category's precision, recall and F1 (scikit-learn's `classification_report`).

use super::{
    EvalError,
    classifiers::ClassifierResult,
    metrics::{Confusion, OpenEndedMetrics, mean_std},
    offline::{OfflineConfig, OfflineResult, SubsetResults, SweepResult},
    open_ended::{MethodRuns, OpenEndedConfig},
    plot::{self, BarChart, LineChart, PlotFormat, Series},
    robustness::Curve,
};
use crate::io::PointCloud;
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value, json};
use sha2::{Digest, Sha256};
use std::{collections::BTreeMap, path::Path};

/// How a result was made, written at the top of its `results.json`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Provenance {
    /// The lense version that computed it.
    pub lense_version: String,
    /// The command line, program name first.
    pub command: Vec<String>,
    /// The data evaluated.
    pub dataset: Option<DatasetIdentity>,
    /// The seed of every random order.
    pub seed: u64,
}

impl Provenance {
    /// The provenance of a run of this lense with `command` on `dataset` with `seed`.
    pub fn new(command: Vec<String>, dataset: Option<DatasetIdentity>, seed: u64) -> Self {
        Provenance {
            lense_version: env!("CARGO_PKG_VERSION").to_owned(),
            command,
            dataset,
            seed,
        }
    }
}

/// Which data a result is about: where it came from, its size and a hash of its contents.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct DatasetIdentity {
    /// The dataset's path (or how it was generated).
    pub path: String,
    /// Number of categories.
    pub categories: usize,
    /// Number of views evaluated.
    pub views: usize,
    /// sha256 (hex) over every category's name and its views' points (x, y, z as
    /// little-endian f32, then r, g, b), in order: the same hash means the same data.
    pub sha256: String,
}

impl DatasetIdentity {
    /// The identity of the views `clouds[c]` of the categories `names` read from `path`.
    pub fn of(path: impl Into<String>, names: &[String], clouds: &[Vec<PointCloud>]) -> Self {
        let mut hash = Sha256::new();
        for (name, views) in names.iter().zip(clouds) {
            hash.update((name.len() as u64).to_le_bytes());
            hash.update(name.as_bytes());
            hash.update((views.len() as u64).to_le_bytes());
            for view in views {
                hash.update((view.points.len() as u64).to_le_bytes());
                for p in &view.points {
                    for v in [p.x, p.y, p.z] {
                        hash.update(v.to_le_bytes());
                    }
                    hash.update([p.r, p.g, p.b]);
                }
            }
        }
        DatasetIdentity {
            path: path.into(),
            categories: names.len(),
            views: clouds.iter().map(Vec::len).sum(),
            sha256: crate::deep::cache::hex(&hash.finalize()),
        }
    }
}

impl DatasetIdentity {
    /// The identity of the data files `files` of the dataset at `path` with `categories`
    /// categories: the hash covers every file's name and bytes, in order.
    pub fn of_files(
        path: impl Into<String>,
        categories: usize,
        files: &[std::path::PathBuf],
    ) -> Result<Self, EvalError> {
        let mut hash = Sha256::new();
        for file in files {
            let name = file.file_name().map(|n| n.to_string_lossy().into_owned());
            let name = name.unwrap_or_default();
            let bytes = std::fs::read(file).map_err(|e| output(file, e))?;
            hash.update((name.len() as u64).to_le_bytes());
            hash.update(name.as_bytes());
            hash.update((bytes.len() as u64).to_le_bytes());
            hash.update(&bytes);
        }
        Ok(DatasetIdentity {
            path: path.into(),
            categories,
            views: files.len(),
            sha256: crate::deep::cache::hex(&hash.finalize()),
        })
    }
}

/// The head of every `results.json`: the provenance, then the category names.
pub(crate) fn head(
    evaluation: &str,
    provenance: &Provenance,
    categories: &[String],
) -> Map<String, Value> {
    let mut out = Map::new();
    out.insert("evaluation".into(), json!(evaluation));
    out.insert("lense_version".into(), json!(provenance.lense_version));
    out.insert("command".into(), json!(provenance.command));
    out.insert("dataset".into(), json!(provenance.dataset));
    out.insert("seed".into(), json!(provenance.seed));
    out.insert("categories".into(), json!(categories));
    out
}

/// scikit-learn's `classification_report` of `confusion` as JSON: per category
/// `precision`, `recall`, `f1-score`, `support`, then `accuracy`, `macro avg` and
/// `weighted avg`.
pub fn classification_report(confusion: &Confusion, categories: &[String]) -> Value {
    let scores = confusion.per_class();
    let mut out = Map::new();
    for (c, s) in scores.iter().enumerate() {
        let name = categories.get(c).cloned().unwrap_or_else(|| c.to_string());
        out.insert(
            name,
            json!({"precision": s.precision, "recall": s.recall, "f1-score": s.f1, "support": s.support}),
        );
    }
    let n = scores.len().max(1) as f64;
    let total: u64 = scores.iter().map(|s| s.support).sum();
    let weight = |s: &super::metrics::ClassScores| s.support as f64 / (total.max(1)) as f64;
    let avg = |f: &dyn Fn(&super::metrics::ClassScores) -> f64, w: bool| -> f64 {
        scores
            .iter()
            .map(|s| f(s) * if w { weight(s) } else { 1.0 / n })
            .sum()
    };
    out.insert("accuracy".into(), json!(confusion.instance_accuracy()));
    for (key, weighted) in [("macro avg", false), ("weighted avg", true)] {
        out.insert(
            key.into(),
            json!({
                "precision": avg(&|s| s.precision, weighted),
                "recall": avg(&|s| s.recall, weighted),
                "f1-score": avg(&|s| s.f1, weighted),
                "support": total,
            }),
        );
    }
    Value::Object(out)
}

/// A plain-text table with left-aligned first column and right-aligned others.
pub fn table(headers: &[&str], rows: &[Vec<String>]) -> String {
    let mut widths: Vec<usize> = headers.iter().map(|h| h.chars().count()).collect();
    for row in rows {
        for (w, cell) in widths.iter_mut().zip(row) {
            *w = (*w).max(cell.chars().count());
        }
    }
    let line = |cells: Vec<&str>| {
        let padded: Vec<String> = cells
            .iter()
            .zip(&widths)
            .enumerate()
            .map(|(i, (c, &w))| {
                if i == 0 {
                    format!("{c:<w$}")
                } else {
                    format!("{c:>w$}")
                }
            })
            .collect();
        padded.join("  ").trim_end().to_string()
    };
    let mut out = vec![line(headers.to_vec())];
    out.push(
        widths
            .iter()
            .map(|&w| "-".repeat(w))
            .collect::<Vec<_>>()
            .join("  "),
    );
    out.extend(
        rows.iter()
            .map(|r| line(r.iter().map(String::as_str).collect())),
    );
    out.join("\n") + "\n"
}

fn f(x: f64) -> String {
    format!("{x:.4}")
}

fn metric_row(name: &str, m: &OpenEndedMetrics) -> Vec<String> {
    vec![
        name.to_string(),
        format!("{:.2}", m.qci),
        format!("{:.2}", m.alc),
        format!("{:.2}", m.aic),
        f(m.gca),
        f(m.apa),
    ]
}

/// The open-ended summary table (paper Table 3 layout).
pub fn open_ended_table(results: &[MethodRuns]) -> String {
    let rows: Vec<Vec<String>> = results
        .iter()
        .map(|r| metric_row(&r.method, &r.mean))
        .collect();
    table(&["method", "QCI", "ALC", "AIC", "GCA", "APA"], &rows)
}

/// The offline summary table.
pub fn offline_table(results: &[OfflineResult]) -> String {
    let rows: Vec<Vec<String>> = results
        .iter()
        .map(|r| {
            vec![
                r.method.clone(),
                f(r.aca),
                f(r.instance_accuracy),
                format!("{:.3}", r.seconds),
            ]
        })
        .collect();
    table(&["method", "ACA", "instance acc.", "seconds"], &rows)
}

/// `results.json` of `eval open-ended`: the provenance and category names, then per method
/// (in the order given) the means `qci`, `alc`, `aic`, `gca`, `apa` and `runs`, one object
/// per run with the same keys plus how it stopped.
pub fn open_ended_json(
    results: &[MethodRuns],
    config: &OpenEndedConfig,
    provenance: &Provenance,
    categories: &[String],
) -> Value {
    let mut methods = Map::new();
    for r in results {
        let mut entry = metrics_json(&r.mean);
        let runs: Vec<Value> = r
            .runs
            .iter()
            .map(|run| {
                let mut v = metrics_json(&run.metrics);
                v["stop"] = json!(run.stop);
                v["protocol_accuracies"] = json!(run.protocol_accuracies);
                v
            })
            .collect();
        entry["runs"] = Value::Array(runs);
        methods.insert(r.method.clone(), entry);
    }
    let mut out = head("open-ended", provenance, categories);
    out.insert("config".into(), json!(config));
    out.insert("methods".into(), Value::Object(methods));
    Value::Object(out)
}

fn metrics_json(m: &OpenEndedMetrics) -> Value {
    json!({ "qci": m.qci, "alc": m.alc, "aic": m.aic, "gca": m.gca, "apa": m.apa })
}

/// Writes `value` as pretty JSON.
pub fn write_json(path: &Path, value: &Value) -> Result<(), EvalError> {
    let text = serde_json::to_string_pretty(value).map_err(|e| output(path, e))?;
    std::fs::write(path, text + "\n").map_err(|e| output(path, e))
}

/// Writes a CSV file; cells containing a comma or quote are quoted.
pub fn write_csv(path: &Path, headers: &[&str], rows: &[Vec<String>]) -> Result<(), EvalError> {
    let cell = |c: &str| {
        if c.contains([',', '"', '\n']) {
            format!("\"{}\"", c.replace('"', "\"\""))
        } else {
            c.to_string()
        }
    };
    let mut text = headers
        .iter()
        .map(|h| cell(h))
        .collect::<Vec<_>>()
        .join(",")
        + "\n";
    for row in rows {
        text += &(row.iter().map(|c| cell(c)).collect::<Vec<_>>().join(",") + "\n");
    }
    std::fs::write(path, text).map_err(|e| output(path, e))
}

fn output(path: &Path, e: impl std::fmt::Display) -> EvalError {
    EvalError::Output {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// A file-name-safe form of a method name.
pub fn slug(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// Writes the open-ended results into `dir`: `results.json`, `runs.csv` (metrics per run),
/// `iterations.csv` (every iteration of every run), and the plots (PNG and/or SVG by
/// `plots`) `protocol_<method>` (first run, paper Fig. 8, with the threshold τ),
/// `global_accuracy` and `instances_per_category`.
pub fn write_open_ended(
    dir: &Path,
    categories: &[String],
    results: &[MethodRuns],
    config: &OpenEndedConfig,
    plots: PlotFormat,
    provenance: &Provenance,
) -> Result<(), EvalError> {
    std::fs::create_dir_all(dir).map_err(|e| output(dir, e))?;
    let json = open_ended_json(results, config, provenance, categories);
    write_json(&dir.join("results.json"), &json)?;
    let name = |c: usize| categories.get(c).cloned().unwrap_or_default();
    let mut runs = Vec::new();
    let mut iterations = Vec::new();
    for r in results {
        for (i, run) in r.runs.iter().enumerate() {
            let mut row = metric_row(&r.method, &run.metrics);
            row.insert(1, (i + 1).to_string());
            row.push(format!("{:?}", run.stop));
            runs.push(row);
            for (k, it) in run.iterations.iter().enumerate() {
                let introduced = run
                    .introductions
                    .iter()
                    .find(|x| x.after == k)
                    .map(|x| name(x.category));
                iterations.push(vec![
                    r.method.clone(),
                    (i + 1).to_string(),
                    (k + 1).to_string(),
                    it.known.to_string(),
                    name(it.category),
                    it.predicted.map(name).unwrap_or_else(|| "unknown".into()),
                    u8::from(it.correct).to_string(),
                    f(it.protocol_accuracy),
                    introduced.unwrap_or_default(),
                ]);
            }
        }
    }
    write_csv(
        &dir.join("runs.csv"),
        &["method", "run", "qci", "alc", "aic", "gca", "apa", "stop"],
        &runs,
    )?;
    let head = [
        "method",
        "run",
        "iteration",
        "known",
        "category",
        "predicted",
        "correct",
        "protocol_accuracy",
        "introduced_before",
    ];
    write_csv(&dir.join("iterations.csv"), &head, &iterations)?;
    for r in results {
        let Some(run) = r.runs.first() else { continue };
        let pa: Vec<(f64, f64)> = run
            .iterations
            .iter()
            .enumerate()
            .map(|(k, it)| ((k + 1) as f64, it.protocol_accuracy))
            .collect();
        let marks: Vec<(f64, String)> = run
            .introductions
            .iter()
            .skip(2)
            .map(|x| (x.after as f64 + 0.5, name(x.category)))
            .collect();
        let series = [(r.method.clone(), pa)];
        let title = format!("Protocol accuracy, run 1: {}", r.method);
        let tau = [(
            config.tau,
            format!(
                "τ = {}: above it the category is learned and the next one introduced",
                config.tau
            ),
        )];
        let chart = LineChart {
            title: &title,
            x_label: "question/correction iteration",
            y_label: "protocol accuracy",
            series: &series,
            hlines: &tau,
            vlines: &marks,
            y_range: Some(0.0..1.05),
        };
        plot::line_chart(
            &dir.join(format!("protocol_{}", slug(&r.method))),
            plots,
            &chart,
        )?;
    }
    let gca: Vec<Series> = results
        .iter()
        .map(|r| {
            (
                r.method.clone(),
                mean_by_key(
                    r.runs
                        .iter()
                        .flat_map(|run| run.gca_vs_learned.iter().map(|&(n, g)| (n, g))),
                ),
            )
        })
        .collect();
    let chart = LineChart {
        title: "Global classification accuracy vs learned categories",
        x_label: "learned categories",
        y_label: "global classification accuracy",
        series: &gca,
        y_range: Some(0.0..1.05),
        ..LineChart::default()
    };
    plot::line_chart(&dir.join("global_accuracy"), plots, &chart)?;
    let bars: Vec<(String, Vec<f64>)> = results
        .iter()
        .map(|r| {
            let per = mean_by_key(
                r.runs
                    .iter()
                    .flat_map(|run| run.instances.iter().map(|&(c, n)| (c, n as f64))),
            );
            let values = (0..categories.len())
                .map(|c| per.iter().find(|p| p.0 as usize == c).map_or(0.0, |p| p.1))
                .collect();
            (r.method.clone(), values)
        })
        .collect();
    let chart = BarChart {
        title: "Stored instances per category (mean over the runs that introduced it)",
        x_label: "category",
        y_label: "stored instances",
        groups: categories,
        series: &bars,
        y_range: None,
    };
    plot::bar_chart(&dir.join("instances_per_category"), plots, &chart)
}

/// Mean of the values sharing a key, sorted by key.
fn mean_by_key(pairs: impl Iterator<Item = (usize, f64)>) -> Vec<(f64, f64)> {
    let mut groups: BTreeMap<usize, Vec<f64>> = BTreeMap::new();
    for (k, v) in pairs {
        groups.entry(k).or_default().push(v);
    }
    groups
        .into_iter()
        .map(|(k, v)| (k as f64, mean_std(&v).0))
        .collect()
}

/// One row per classifier-comparison cell (classifier, representation, ACA, instance
/// accuracy, seconds with `seconds_decimals` decimals), for the text table and the CSV alike.
fn classifier_rows(results: &[ClassifierResult], seconds_decimals: usize) -> Vec<Vec<String>> {
    results
        .iter()
        .map(|c| {
            vec![
                c.classifier.label(),
                c.representation.clone(),
                f(c.aca),
                f(c.instance_accuracy),
                format!("{:.*}", seconds_decimals, c.seconds),
            ]
        })
        .collect()
}

/// Everything `eval offline` measured; the optional experiments stay empty when not asked.
#[derive(Debug, Clone, Default, Serialize)]
pub struct OfflineReport {
    /// Cross-validation settings.
    pub config: OfflineConfig,
    /// One result per method.
    pub methods: Vec<OfflineResult>,
    /// The distance comparison.
    pub distance_sweep: Vec<SweepResult>,
    /// Accuracy on growing category subsets.
    pub scalability: Vec<SubsetResults>,
    /// The classifier comparison (paper Table 1).
    pub classifiers: Vec<ClassifierResult>,
    /// Accuracy against Gaussian noise σ (mm) on the test views.
    pub noise: Vec<Curve>,
    /// Accuracy against the voxel size (mm) of the downsampled test views.
    pub downsampling: Vec<Curve>,
    /// The files the plots are written as.
    #[serde(skip)]
    pub plots: PlotFormat,
    /// How the results were made.
    pub provenance: Provenance,
    /// The category names, in the confusion matrices' order.
    pub categories: Vec<String>,
}

impl OfflineReport {
    /// The report as text tables.
    pub fn tables(&self) -> String {
        let mut out = offline_table(&self.methods);
        if !self.distance_sweep.is_empty() {
            let rows: Vec<Vec<String>> = self
                .distance_sweep
                .iter()
                .map(|s| {
                    vec![
                        s.method.clone(),
                        s.distance.into(),
                        f(s.result.aca),
                        f(s.result.instance_accuracy),
                    ]
                })
                .collect();
            out += &format!(
                "\nDistance functions\n{}",
                table(&["method", "distance", "ACA", "instance acc."], &rows)
            );
        }
        if !self.scalability.is_empty() {
            let rows: Vec<Vec<String>> = self
                .scalability
                .iter()
                .flat_map(|s| {
                    s.results.iter().map(move |r| {
                        vec![
                            r.method.clone(),
                            s.categories.to_string(),
                            f(r.aca),
                            format!("{:.3}", r.seconds),
                        ]
                    })
                })
                .collect();
            out += &format!(
                "\nScalability\n{}",
                table(&["method", "categories", "ACA", "seconds"], &rows)
            );
        }
        if !self.classifiers.is_empty() {
            let rows = classifier_rows(&self.classifiers, 3);
            out += &format!(
                "\nClassifiers\n{}",
                table(
                    &[
                        "classifier",
                        "representation",
                        "ACA",
                        "instance acc.",
                        "seconds"
                    ],
                    &rows
                )
            );
        }
        for (title, curves) in [
            ("Gaussian noise (mm)", &self.noise),
            ("Downsampling voxel (mm)", &self.downsampling),
        ] {
            if !curves.is_empty() {
                out += &format!(
                    "\n{title}\n{}",
                    table(
                        &["method", "level", "ACA", "instance acc."],
                        &curve_rows(curves)
                    )
                );
            }
        }
        out
    }

    /// `results.json`: the provenance and category names, then `methods` maps each method
    /// (in the order given) to its `aca`, `instance_accuracy`, `seconds`, `confusion` (rows:
    /// true category) and `report` ([`classification_report`]); the other experiments
    /// follow as lists.
    pub fn json(&self) -> Value {
        let mut methods = Map::new();
        for r in &self.methods {
            let v = json!({
                "aca": r.aca,
                "instance_accuracy": r.instance_accuracy,
                "seconds": r.seconds,
                "confusion": r.confusion.rows(),
                "report": classification_report(&r.confusion, &self.categories),
            });
            methods.insert(r.method.clone(), v);
        }
        let mut out = head("offline", &self.provenance, &self.categories);
        let rest = json!({
            "config": self.config,
            "methods": methods,
            "distance_sweep": self.distance_sweep.iter().map(|s| json!({"method": s.method, "distance": s.distance, "aca": s.result.aca, "instance_accuracy": s.result.instance_accuracy, "seconds": s.result.seconds})).collect::<Vec<_>>(),
            "scalability": self.scalability.iter().map(|s| json!({"categories": s.categories, "names": s.names, "methods": s.results.iter().map(|r| json!({"method": r.method, "aca": r.aca, "instance_accuracy": r.instance_accuracy, "seconds": r.seconds})).collect::<Vec<_>>()})).collect::<Vec<_>>(),
            "classifiers": self.classifiers,
            "noise": self.noise,
            "downsampling": self.downsampling,
        });
        if let Value::Object(rest) = rest {
            out.extend(rest);
        }
        Value::Object(out)
    }

    /// Writes `results.json`, one CSV per experiment and the plots into `dir`.
    pub fn write(&self, dir: &Path) -> Result<(), EvalError> {
        std::fs::create_dir_all(dir).map_err(|e| output(dir, e))?;
        write_json(&dir.join("results.json"), &self.json())?;
        let rows: Vec<Vec<String>> = self
            .methods
            .iter()
            .map(|r| {
                vec![
                    r.method.clone(),
                    f(r.aca),
                    f(r.instance_accuracy),
                    format!("{:.4}", r.seconds),
                ]
            })
            .collect();
        write_csv(
            &dir.join("methods.csv"),
            &["method", "aca", "instance_accuracy", "seconds"],
            &rows,
        )?;
        let name = |c: usize| {
            self.categories
                .get(c)
                .cloned()
                .unwrap_or_else(|| c.to_string())
        };
        for r in &self.methods {
            let mut head = vec!["true\\predicted".to_string()];
            head.extend((0..r.confusion.categories()).map(name));
            head.push("unknown".into());
            let heads: Vec<&str> = head.iter().map(String::as_str).collect();
            let rows: Vec<Vec<String>> = r
                .confusion
                .rows()
                .iter()
                .enumerate()
                .map(|(t, row)| {
                    std::iter::once(name(t))
                        .chain(row.iter().map(u64::to_string))
                        .chain(std::iter::once(r.confusion.unknown(t).to_string()))
                        .collect()
                })
                .collect();
            write_csv(
                &dir.join(format!("confusion_{}.csv", slug(&r.method))),
                &heads,
                &rows,
            )?;
            let scores: Vec<Vec<String>> = r
                .confusion
                .per_class()
                .iter()
                .enumerate()
                .map(|(c, s)| {
                    vec![
                        name(c),
                        f(s.precision),
                        f(s.recall),
                        f(s.f1),
                        s.support.to_string(),
                    ]
                })
                .collect();
            write_csv(
                &dir.join(format!("report_{}.csv", slug(&r.method))),
                &["category", "precision", "recall", "f1-score", "support"],
                &scores,
            )?;
        }
        if !self.distance_sweep.is_empty() {
            self.write_sweep(dir)?;
        }
        if !self.scalability.is_empty() {
            self.write_scalability(dir)?;
        }
        if !self.classifiers.is_empty() {
            let rows = classifier_rows(&self.classifiers, 4);
            write_csv(
                &dir.join("classifiers.csv"),
                &[
                    "classifier",
                    "representation",
                    "aca",
                    "instance_accuracy",
                    "seconds",
                ],
                &rows,
            )?;
        }
        for (stem, label, curves) in [
            ("noise", "Gaussian noise sigma (mm)", &self.noise),
            ("downsampling", "voxel size (mm)", &self.downsampling),
        ] {
            if curves.is_empty() {
                continue;
            }
            write_csv(
                &dir.join(format!("{stem}.csv")),
                &["method", "level", "aca", "instance_accuracy"],
                &curve_rows(curves),
            )?;
            let series: Vec<Series> = curves
                .iter()
                .map(|c| {
                    (
                        c.method.clone(),
                        c.points.iter().map(|p| (p.level, p.aca)).collect(),
                    )
                })
                .collect();
            let title = format!("Average class accuracy vs {label}");
            let chart = LineChart {
                title: &title,
                x_label: label,
                y_label: "average class accuracy",
                series: &series,
                y_range: Some(0.0..1.05),
                ..LineChart::default()
            };
            plot::line_chart(&dir.join(stem), self.plots, &chart)?;
        }
        Ok(())
    }

    fn write_sweep(&self, dir: &Path) -> Result<(), EvalError> {
        let rows: Vec<Vec<String>> = self
            .distance_sweep
            .iter()
            .map(|s| {
                vec![
                    s.method.clone(),
                    s.distance.into(),
                    f(s.result.aca),
                    f(s.result.instance_accuracy),
                    format!("{:.4}", s.result.seconds),
                ]
            })
            .collect();
        write_csv(
            &dir.join("distance_sweep.csv"),
            &["method", "distance", "aca", "instance_accuracy", "seconds"],
            &rows,
        )?;
        let mut distances: Vec<String> = Vec::new();
        let mut methods: Vec<String> = Vec::new();
        for s in &self.distance_sweep {
            if !distances.iter().any(|d| d == s.distance) {
                distances.push(s.distance.into());
            }
            if !methods.contains(&s.method) {
                methods.push(s.method.clone());
            }
        }
        let series: Vec<(String, Vec<f64>)> = methods
            .iter()
            .map(|m| {
                let aca = |d: &String| {
                    self.distance_sweep
                        .iter()
                        .find(|s| &s.method == m && s.distance == d)
                        .map_or(0.0, |s| s.result.aca)
                };
                (m.clone(), distances.iter().map(aca).collect())
            })
            .collect();
        let chart = BarChart {
            title: "Average class accuracy vs distance function",
            x_label: "distance function",
            y_label: "average class accuracy",
            groups: &distances,
            series: &series,
            y_range: Some(0.0..1.0),
        };
        plot::bar_chart(&dir.join("distance_sweep"), self.plots, &chart)
    }

    fn write_scalability(&self, dir: &Path) -> Result<(), EvalError> {
        let rows: Vec<Vec<String>> = self
            .scalability
            .iter()
            .flat_map(|s| {
                s.results.iter().map(move |r| {
                    vec![
                        r.method.clone(),
                        s.categories.to_string(),
                        f(r.aca),
                        f(r.instance_accuracy),
                        format!("{:.4}", r.seconds),
                    ]
                })
            })
            .collect();
        write_csv(
            &dir.join("scalability.csv"),
            &[
                "method",
                "categories",
                "aca",
                "instance_accuracy",
                "seconds",
            ],
            &rows,
        )?;
        let mut series: Vec<Series> = Vec::new();
        for s in &self.scalability {
            for r in &s.results {
                match series.iter_mut().find(|(m, _)| m == &r.method) {
                    Some((_, pts)) => pts.push((s.categories as f64, r.aca)),
                    None => series.push((r.method.clone(), vec![(s.categories as f64, r.aca)])),
                }
            }
        }
        let chart = LineChart {
            title: "Average class accuracy vs number of categories",
            x_label: "categories",
            y_label: "average class accuracy",
            series: &series,
            y_range: Some(0.0..1.05),
            ..LineChart::default()
        };
        plot::line_chart(&dir.join("scalability"), self.plots, &chart)
    }
}

fn curve_rows(curves: &[Curve]) -> Vec<Vec<String>> {
    curves
        .iter()
        .flat_map(|c| {
            c.points.iter().map(move |p| {
                vec![
                    c.method.clone(),
                    format!("{}", p.level),
                    f(p.aca),
                    f(p.instance_accuracy),
                ]
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tables_align_and_csv_quotes() {
        let t = table(&["a", "bb"], &[vec!["xyz".into(), "1".into()]]);
        assert_eq!(t, "a    bb\n---  --\nxyz   1\n");
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("t.csv");
        write_csv(
            &p,
            &["m", "v"],
            &[vec!["ensemble:a+b,c".into(), "say \"hi\"".into()]],
        )
        .unwrap();
        assert_eq!(
            std::fs::read_to_string(&p).unwrap(),
            "m,v\n\"ensemble:a+b,c\",\"say \"\"hi\"\"\"\n"
        );
        assert_eq!(
            slug("ensemble:esf:motyka:3+good"),
            "ensemble_esf_motyka_3_good"
        );
    }

    #[test]
    fn classifier_rows_serve_table_and_csv() {
        let cell = ClassifierResult {
            classifier: crate::eval::classifiers::Classifier::Qda { reg: 1e-4 },
            representation: "esf".into(),
            aca: 0.5,
            instance_accuracy: 0.25,
            seconds: 1.23456,
        };
        let report = OfflineReport {
            classifiers: vec![cell.clone()],
            ..OfflineReport::default()
        };
        assert_eq!(
            classifier_rows(std::slice::from_ref(&cell), 3)[0][4],
            "1.235"
        );
        assert!(
            report.tables().contains("qda@0.0001"),
            "{}",
            report.tables()
        );
        let dir = tempfile::tempdir().unwrap();
        report.write(dir.path()).unwrap();
        let csv = std::fs::read_to_string(dir.path().join("classifiers.csv")).unwrap();
        let fields = classifier_rows(&[cell], 4).remove(0);
        assert_eq!(fields[4], "1.2346");
        assert!(csv.ends_with(&format!("{}\n", fields.join(","))), "{csv}");
    }
}
