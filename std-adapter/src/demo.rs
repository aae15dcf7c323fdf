//! `lense demo`: the whole pipeline on the built-in synthetic dataset, with nothing
//! downloaded — render household objects with the virtual RGB-D camera, describe every view
//! with GOOD, ESF, VFH and GRSD, run the simulated user (open-ended, paper §4.5) and a k-fold
//! offline evaluation (paper §4.3) of the handcrafted ensemble against its members, print the
//! tables and write results and plots.

use crate::{
    eval::features::{self, OnFailure},
    eval::{
        EvalError, FeatureSet, Progress,
        method::Method,
        offline::{self, OfflineConfig},
        open_ended::{self, MethodRuns, OpenEndedConfig},
        plot::PlotFormat,
        report::{self, DatasetIdentity, OfflineReport, Provenance},
    },
    io::PointCloud,
    representation::Context,
    synth::{self, SynthConfig, SynthError},
};
use std::path::PathBuf;

/// What the demo runs.
#[derive(Debug, Clone)]
pub struct DemoConfig {
    /// Synthetic categories (of the 12+ procedural ones).
    pub categories: usize,
    /// Instances per category.
    pub instances: usize,
    /// Views per instance.
    pub views: usize,
    /// Open-ended runs.
    pub runs: usize,
    /// Offline folds.
    pub folds: usize,
    /// Seed of the data, the orders and the folds.
    pub seed: u64,
    /// Where results and plots go.
    pub out: PathBuf,
    /// A CNN model config: when given, the deep learner and the mixed ensemble join in.
    pub model: Option<PathBuf>,
    /// The files each plot is written as.
    pub plots: PlotFormat,
}

impl Default for DemoConfig {
    fn default() -> Self {
        DemoConfig {
            categories: 12,
            instances: 3,
            views: 10,
            runs: 3,
            folds: 5,
            seed: 1,
            out: PathBuf::from("lense-demo"),
            model: None,
            plots: PlotFormat::default(),
        }
    }
}

/// The demo's methods: the handcrafted ensemble (paper: "handcrafted-only") and its members.
pub const METHODS: &str = "ensemble:good+esf+vfh+grsd,good,esf,vfh,grsd";
/// Added when a model is configured: the paper's mixed ensemble and the deep learner alone.
pub const DEEP_METHODS: &str = "ensemble:esf+good+deep,deep";
/// Where `scripts/setup-model.sh` puts the default model's config.
pub const DEFAULT_MODEL: &str = "models/efficientnet_lite0.toml";

/// Why the demo failed.
#[derive(Debug, thiserror::Error)]
pub enum DemoError {
    /// Generating the synthetic data failed.
    #[error(transparent)]
    Synth(#[from] SynthError),
    /// Describing or evaluating failed (the CNN model too).
    #[error(transparent)]
    Eval(#[from] EvalError),
}

/// What the demo measured.
#[derive(Debug)]
pub struct DemoReport {
    /// Number of synthetic views generated.
    pub views: usize,
    /// The open-ended results, one per method.
    pub open_ended: Vec<MethodRuns>,
    /// The offline results.
    pub offline: OfflineReport,
}

impl DemoReport {
    /// Both result tables as text.
    pub fn tables(&self) -> String {
        format!(
            "open-ended (simulated user), {} runs:\n{}\noffline k-fold:\n{}",
            self.open_ended.first().map_or(0, |m| m.runs.len()),
            report::open_ended_table(&self.open_ended),
            self.offline.tables()
        )
    }
}

/// The demo's methods: [`METHODS`], and [`DEEP_METHODS`] when a model is configured.
fn methods(config: &DemoConfig) -> Result<Vec<Method>, EvalError> {
    let mut methods = Method::parse_list(METHODS)?;
    if config.model.is_some() {
        methods.extend(Method::parse_list(DEEP_METHODS)?);
    }
    Ok(methods)
}

/// The synthetic dataset, described by every representation of the demo's methods, and its
/// identity.
pub fn synthetic_features(
    config: &DemoConfig,
    progress: &dyn Progress,
) -> Result<(FeatureSet, DatasetIdentity), DemoError> {
    let synth = SynthConfig {
        categories: Some(config.categories),
        instances: config.instances,
        views: config.views,
        seed: config.seed,
        ..SynthConfig::default()
    };
    let mut categories: Vec<String> = Vec::new();
    let mut clouds: Vec<Vec<PointCloud>> = Vec::new();
    for view in synth::generate(&synth)? {
        match categories.iter().position(|c| *c == view.category) {
            Some(c) => clouds[c].push(view.cloud),
            None => {
                categories.push(view.category);
                clouds.push(vec![view.cloud]);
            }
        }
    }
    let identity = DatasetIdentity::of(
        format!(
            "synthetic: {} categories x {} instances x {} views, seed {}",
            config.categories, config.instances, config.views, config.seed
        ),
        &categories,
        &clouds,
    );
    let context = Context::with_models(config.model.iter().cloned().collect());
    let (_, representations) = features::prepare(&methods(config)?, &[], &context)?;
    let total: usize = clouds.iter().map(Vec::len).sum();
    progress.start((total * representations.len()) as u64);
    let computed = features::compute(
        &categories,
        &clouds,
        &representations,
        OnFailure::Skip,
        None,
        progress,
    )?;
    Ok((computed.set, identity))
}

/// Runs the demo and writes `open-ended/` and `offline/` results under `config.out`.
pub fn run(config: &DemoConfig, progress: &dyn Progress) -> Result<DemoReport, DemoError> {
    let (set, identity) = synthetic_features(config, progress)?;
    let methods = methods(config)?;
    let provenance = Provenance::new(std::env::args().collect(), Some(identity), config.seed);
    let oe_config = OpenEndedConfig {
        runs: config.runs,
        seed: config.seed,
        ..OpenEndedConfig::default()
    };
    progress.start((methods.len() * config.runs) as u64);
    let open_ended = open_ended::run(&set, &methods, &oe_config, progress)?;
    report::write_open_ended(
        &config.out.join("open-ended"),
        set.categories(),
        &open_ended,
        &oe_config,
        config.plots,
        &provenance,
    )?;
    let off_config = OfflineConfig {
        folds: config.folds,
        seed: config.seed,
    };
    progress.start((methods.len() * config.folds) as u64);
    let methods_offline = offline::run(&set, &methods, &off_config, progress)?;
    let offline = OfflineReport {
        config: off_config,
        methods: methods_offline,
        plots: config.plots,
        provenance,
        categories: set.categories().to_vec(),
        ..OfflineReport::default()
    };
    offline.write(&config.out.join("offline"))?;
    Ok(DemoReport {
        views: set.len(),
        open_ended,
        offline,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eval::ProgressBar;

    #[test]
    fn small_demo_runs_end_to_end_and_writes_results() {
        let dir = tempfile::tempdir().unwrap();
        let config = DemoConfig {
            categories: 4,
            instances: 2,
            views: 4,
            runs: 1,
            folds: 2,
            seed: 3,
            out: dir.path().to_owned(),
            model: None,
            plots: PlotFormat::Both,
        };
        let report = run(&config, &ProgressBar::hidden()).unwrap();
        assert_eq!(report.views, 4 * 2 * 4);
        assert_eq!(report.open_ended.len(), 5);
        assert_eq!(report.offline.methods.len(), 5);
        for m in &report.offline.methods {
            assert!((0.0..=1.0).contains(&m.aca), "{}: {}", m.method, m.aca);
        }
        let json: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(dir.path().join("open-ended/results.json")).unwrap(),
        )
        .unwrap();
        let text = json.to_string();
        for key in ["qci", "alc", "aic", "gca", "apa", "runs"] {
            assert!(text.contains(key), "results.json lacks {key}");
        }
        assert!(dir.path().join("offline/results.json").is_file());
        for ext in ["png", "svg"] {
            let plot = dir.path().join(format!("open-ended/global_accuracy.{ext}"));
            assert_eq!(
                plot.is_file(),
                crate::eval::plot::ENABLED,
                "{}",
                plot.display()
            );
        }
        assert!(
            report
                .tables()
                .contains("ensemble:good:motyka:3+esf:motyka:3"),
            "{}",
            report.tables()
        );
    }
}
