//! Results for people and for scripts: aligned text tables, and an output folder with
//! `results.json`, CSV files and PNG plots ([`super::plot`]).

use super::{
    EvalError, FeatureSet,
    classifiers::ClassifierResult,
    metrics::{OpenEndedMetrics, mean_std},
    offline::{OfflineConfig, OfflineResult, SubsetResults, SweepResult},
    open_ended::{MethodRuns, OpenEndedConfig},
    plot::{self, LineChart, Series},
    robustness::Curve,
};
use serde::Serialize;
use serde_json::{Map, Value, json};
use std::{collections::BTreeMap, path::Path};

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

/// `results.json` of `eval open-ended`: per method the means `qci`, `alc`, `aic`, `gca`,
/// `apa` and `runs`, one object per run with the same keys plus how it stopped.
pub fn open_ended_json(results: &[MethodRuns], config: &OpenEndedConfig) -> Value {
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
    json!({ "evaluation": "open-ended", "config": config, "methods": methods })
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
/// `iterations.csv` (every iteration of every run), and the plots `protocol_<method>.png`
/// (first run, paper Fig. 8), `global_accuracy.png` and `instances_per_category.png`.
pub fn write_open_ended(
    dir: &Path,
    set: &FeatureSet,
    results: &[MethodRuns],
    config: &OpenEndedConfig,
) -> Result<(), EvalError> {
    std::fs::create_dir_all(dir).map_err(|e| output(dir, e))?;
    write_json(&dir.join("results.json"), &open_ended_json(results, config))?;
    let name = |c: usize| set.categories().get(c).cloned().unwrap_or_default();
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
        let chart = LineChart {
            title: &title,
            x_label: "question/correction iteration",
            y_label: "protocol accuracy",
            series: &series,
            hlines: &[config.tau],
            vlines: &marks,
            y_range: Some(0.0..1.05),
        };
        plot::line_chart(
            &dir.join(format!("protocol_{}.png", slug(&r.method))),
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
        hlines: &[config.tau],
        y_range: Some(0.0..1.05),
        ..LineChart::default()
    };
    plot::line_chart(&dir.join("global_accuracy.png"), &chart)?;
    let bars: Vec<(String, Vec<f64>)> = results
        .iter()
        .map(|r| {
            let per = mean_by_key(
                r.runs
                    .iter()
                    .flat_map(|run| run.instances.iter().map(|&(c, n)| (c, n as f64))),
            );
            let values = (0..set.categories().len())
                .map(|c| per.iter().find(|p| p.0 as usize == c).map_or(0.0, |p| p.1))
                .collect();
            (r.method.clone(), values)
        })
        .collect();
    let title = "Stored instances per category (mean over the runs that introduced it)";
    plot::bar_chart(
        &dir.join("instances_per_category.png"),
        title,
        "instances",
        set.categories(),
        &bars,
    )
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

    /// `results.json`: `methods` maps each method to its `aca`, `instance_accuracy`,
    /// `seconds` and `confusion`; the other experiments follow as lists.
    pub fn json(&self) -> Value {
        let mut methods = Map::new();
        for r in &self.methods {
            let v = json!({ "aca": r.aca, "instance_accuracy": r.instance_accuracy, "seconds": r.seconds, "confusion": r.confusion.rows() });
            methods.insert(r.method.clone(), v);
        }
        json!({
            "evaluation": "offline",
            "config": self.config,
            "methods": methods,
            "distance_sweep": self.distance_sweep.iter().map(|s| json!({"method": s.method, "distance": s.distance, "aca": s.result.aca, "instance_accuracy": s.result.instance_accuracy, "seconds": s.result.seconds})).collect::<Vec<_>>(),
            "scalability": self.scalability.iter().map(|s| json!({"categories": s.categories, "names": s.names, "methods": s.results.iter().map(|r| json!({"method": r.method, "aca": r.aca, "instance_accuracy": r.instance_accuracy, "seconds": r.seconds})).collect::<Vec<_>>()})).collect::<Vec<_>>(),
            "classifiers": self.classifiers,
            "noise": self.noise,
            "downsampling": self.downsampling,
        })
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
        for r in &self.methods {
            let mut head = vec!["true\\predicted".to_string()];
            head.extend((0..r.confusion.categories()).map(|c| c.to_string()));
            let heads: Vec<&str> = head.iter().map(String::as_str).collect();
            let rows: Vec<Vec<String>> = r
                .confusion
                .rows()
                .iter()
                .enumerate()
                .map(|(t, row)| {
                    std::iter::once(t.to_string())
                        .chain(row.iter().map(u64::to_string))
                        .collect()
                })
                .collect();
            write_csv(
                &dir.join(format!("confusion_{}.csv", slug(&r.method))),
                &heads,
                &rows,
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
            plot::line_chart(&dir.join(format!("{stem}.png")), &chart)?;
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
        plot::bar_chart(
            &dir.join("distance_sweep.png"),
            "Average class accuracy vs distance function",
            "average class accuracy",
            &distances,
            &series,
        )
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
        plot::line_chart(&dir.join("scalability.png"), &chart)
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
