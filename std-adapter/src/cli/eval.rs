//! `lense eval open-ended|offline DATASET --method M ...`: the paper's evaluations
//! ([`lense::eval`]) on a dataset of views. Features are computed once per view; results are
//! printed as tables and, with `--out DIR`, written as `results.json`, CSV and PNG files.

use indicatif::{ProgressBar, ProgressStyle};
use lense::{
    deep::Pooling,
    eval::{
        FeatureSet,
        classifiers::{self, Classifier},
        data::{DataSpec, EvalData},
        features::{self, OnFailure},
        method::{MemberSpec, Method},
        offline::{self, OfflineConfig},
        open_ended::{self, OpenEndedConfig},
        open_set::{self, OpenSetConfig},
        report::{self, DatasetIdentity, OfflineReport, Provenance},
        robustness::{self, Perturbation},
    },
    representation::Context,
};
use lense_core::learning::{
    distance::Distance, ensemble::Fusion, quantize::Quantization, unknown::UnknownThreshold,
};
use std::path::PathBuf;

/// `--method`'s long help: the syntax, then every representation with its defaults.
fn method_help() -> String {
    format!(
        "A method: `good`, `esf:motyka:3`, `ensemble:esf+good+vfh`, `good(bins=15)`, ... \
         (repeat, or separate with commas). Members are \
         `representation[(key=value,...)][:distance[:k[:unknown[:quantization]]]]`; a value list `a|b` is a grid, one \
         method per value (`good(bins=5|9|15)`, `ensemble:esf+good(bins=5|9)`). \
         Representations and their defaults:\n{}",
        lense::representation::catalogue()
    )
}

/// Arguments of `lense eval`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(subcommand)]
    command: EvalCommand,
}

#[derive(Debug, clap::Subcommand)]
enum EvalCommand {
    /// The simulated-user protocol (paper §4.6): QCI, ALC, AIC, GCA, APA per method.
    OpenEnded(OpenEndedArgs),
    /// Stratified k-fold cross-validation (paper §4.3–4.4), with optional distance sweep,
    /// category subsets, classifier comparison and robustness curves.
    Offline(OfflineArgs),
    /// Unknown objects: teach N categories with a few views, ask views of those and of the
    /// held-back ones; known accuracy, unknown recall/precision, AUROC per method. Members
    /// without a threshold use `--unknown` [default here: auto].
    OpenSet(OpenSetArgs),
    /// Tabletop segmentation against per-point ground truth (mOSD format): P/R/F1 of objects
    /// matched at IoU >= 0.5, mIoU, over-/under-segmentation, per scene group.
    Segmentation(super::segment::EvalArgs),
    /// Recognition in clutter: teach every category from isolated views, segment every
    /// scene, recognise every segment; accuracy per ground-truth object and whether
    /// segmentation or recognition caused each miss.
    Scenes(super::scene::EvalArgs),
}

/// What both evaluations need: data, methods, seed, output.
#[derive(Debug, clap::Args)]
pub(super) struct DataArgs {
    /// Dataset: a folder of category folders or of `.tar.xz` archives (layout detected).
    dataset: PathBuf,
    /// A method: `good`, `esf:motyka:3`, `ensemble:esf+good+vfh`, `good(bins=15)`, ...
    /// (repeat, or separate with commas). Members are
    /// `representation[(key=value,...)][:distance[:k[:unknown[:quantization]]]]`; a value list `a|b` is a grid, one
    /// method per value (`good(bins=5|9|15)`).
    #[arg(long = "method", required = true, long_help = method_help(), value_parser = super::options::method_list)]
    methods: Vec<String>,
    /// Use only the first N views of each category (dataset order).
    #[arg(long)]
    views_per_category: Option<usize>,
    /// Model config of `deep` members that name none (e.g. models/efficientnet_lite0.toml).
    #[arg(long)]
    pub(super) model: Option<PathBuf>,
    /// Cache the CNN embeddings in this folder.
    #[arg(long)]
    embedding_cache: Option<PathBuf>,
    /// How `deep` members that do not say (`deep(pooling=...)`) combine their six view
    /// embeddings [default: avg].
    #[arg(long, value_enum)]
    pooling: Option<Pooling>,
    /// Concatenation order of `deep` members that do not say (`deep(order=...)`): axes,
    /// occupancy or entropy [default: occupancy].
    #[arg(long, value_parser = lense::deep::parse_view_order)]
    view_order: Option<lense_core::geometry::views::ViewOrder>,
    /// Fusion rule of ensemble methods that name none (`ensemble(fusion=NAME):…`): `vote`
    /// (the paper's majority), `accuracy` (each member weighted by how often it named a
    /// taught view's category before storing it), `distance` (members' log distances
    /// weighted by how well each separates the categories of its memory); several,
    /// comma-separated, run each ensemble once per rule [default: vote].
    #[arg(long, value_delimiter = ',', value_parser = super::options::fusion())]
    fusion: Vec<Fusion>,
    /// Unknown threshold of members that set none (`esf:motyka:3:auto`): `off` (the paper's
    /// protocols), `auto` (calibrated from the memory) or a distance [default: off].
    #[arg(long, value_parser = super::options::unknown)]
    unknown: Option<UnknownThreshold>,
    /// How the memories of members that do not say (`esf:motyka:3:off:u8`) store their
    /// instances: `off` (full precision), `u16` or `u8` (lense_core::learning::quantize);
    /// several, comma-separated, run each method once per setting [default: off].
    #[arg(long, value_delimiter = ',', value_parser = super::options::quantization)]
    quantize: Vec<Quantization>,
    /// Seed of every random order (folds, category and view orders, noise).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Write results.json, CSV files and plots into this folder.
    #[arg(long)]
    pub(super) out: Option<PathBuf>,
    /// The files each plot is written as.
    #[arg(long, value_enum, default_value_t)]
    plot_format: super::options::PlotFormatArg,
}

#[derive(Debug, clap::Args)]
struct OpenSetArgs {
    #[command(flatten)]
    data: DataArgs,
    /// Categories taught; the others are held back as unknown.
    #[arg(long, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..))]
    known: usize,
    /// Views taught per known category (the open-ended protocol's 3).
    #[arg(long, default_value_t = 3, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..))]
    teach_views: usize,
    /// Independent runs, each with its own random choice of known categories and views.
    #[arg(long, default_value_t = 10, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..))]
    runs: usize,
}

#[derive(Debug, clap::Args)]
struct OpenEndedArgs {
    #[command(flatten)]
    data: DataArgs,
    /// Independent runs (experiments), at least 1.
    #[arg(long, default_value_t = 10, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..))]
    runs: usize,
    /// Protocol threshold τ.
    #[arg(long, default_value_t = 0.67)]
    tau: f64,
    /// Failing window checks before the user gives up.
    #[arg(long, default_value_t = 100)]
    patience: usize,
    /// Use the lab code's sliding window of 3n − 1 results instead of 3n.
    #[arg(long)]
    lab_window: bool,
}

#[derive(Debug, clap::Args)]
struct OfflineArgs {
    #[command(flatten)]
    data: DataArgs,
    /// Number of folds.
    #[arg(long, default_value_t = 10)]
    folds: usize,
    /// Also run every method with each of the paper's ten distance functions.
    #[arg(long)]
    distance_sweep: bool,
    /// Also run on random subsets of this many categories (e.g. 5,10,15,20).
    #[arg(long, value_delimiter = ',')]
    category_subsets: Vec<usize>,
    /// Also compare classifiers on every representation of the methods (knn, gnb, dt, qda,
    /// mlp, svm, logreg; default the paper's six). `qda@REG` is QDA with another ridge
    /// (fraction of the mean feature variance, default 0.01); list several to sweep it.
    #[arg(long, num_args = 0..=1, default_missing_value = "knn,gnb,dt,qda,mlp,svm",
          value_parser = super::options::classifiers)]
    classifiers: Option<super::options::Classifiers>,
    /// Also test on views with Gaussian noise of these σ, metres or with a unit (e.g.
    /// 1mm,2mm,...,10mm or 0.001,0.002,...), each at most 0.1 m.
    #[arg(long, value_delimiter = ',', value_parser = super::options::level)]
    noise: Vec<f64>,
    /// Also test on views voxel-downsampled with these leaf sizes, metres or with a unit
    /// (e.g. 1mm,...,10mm), each at most 0.1 m.
    #[arg(long, value_delimiter = ',', value_parser = super::options::level)]
    downsample: Vec<f64>,
}

/// Runs `lense eval`.
pub fn run(args: Args) -> anyhow::Result<()> {
    match args.command {
        EvalCommand::OpenEnded(a) => open_ended_cmd(a),
        EvalCommand::Offline(a) => offline_cmd(a),
        EvalCommand::OpenSet(a) => open_set_cmd(a),
        EvalCommand::Segmentation(a) => super::segment::eval(a),
        EvalCommand::Scenes(a) => super::scene::eval(a),
    }
}

fn bar(len: u64, what: &str) -> ProgressBar {
    let style = ProgressStyle::with_template(
        "{msg:>24} [{bar:40}] {pos}/{len} {elapsed_precise} (eta {eta})",
    )
    .map(|s| s.progress_chars("=> "))
    .unwrap_or_else(|_| ProgressStyle::default_bar());
    ProgressBar::new(len)
        .with_style(style)
        .with_message(what.to_string())
}

impl DataArgs {
    /// What building the representations needs: the models and the embedding cache.
    pub(super) fn context(&self, cache: bool) -> Context {
        Context::new(
            self.model.iter().cloned().collect(),
            self.embedding_cache.clone().filter(|_| cache),
        )
    }

    /// Parameters set on every member whose kind has them and does not give them.
    pub(super) fn defaults(&self) -> Vec<(&'static str, String)> {
        let pooling = self.pooling.map(|p| {
            let name = clap::ValueEnum::to_possible_value(&p).map(|v| v.get_name().to_owned());
            ("pooling", name.unwrap_or_default())
        });
        let order = self
            .view_order
            .map(|o| ("order", format!("{o:?}").to_lowercase()));
        pooling.into_iter().chain(order).collect()
    }
}

/// The methods of `--method`, each ensemble once per `--fusion` rule, each method once per
/// `--quantize` setting for its members that set none, members without a threshold given
/// `--unknown`'s.
fn methods(data: &DataArgs) -> anyhow::Result<Vec<Method>> {
    let mut methods = Vec::new();
    for method in data.methods.iter().map(|m| Method::parse_list(m)) {
        for method in method? {
            let method = match data.unknown {
                Some(unknown) => with_member_defaults(&method, |m| {
                    if m.unknown == UnknownThreshold::Off {
                        m.unknown = unknown;
                    }
                }),
                None => method,
            };
            let fused =
                if method.is_ensemble() && method.fusion == Fusion::Vote && !data.fusion.is_empty()
                {
                    data.fusion.iter().map(|&f| method.with_fusion(f)).collect()
                } else {
                    vec![method]
                };
            for method in fused {
                if data.quantize.is_empty() {
                    methods.push(method);
                } else {
                    methods.extend(data.quantize.iter().map(|&q| {
                        with_member_defaults(&method, |m| {
                            if m.quantization == Quantization::Off {
                                m.quantization = q;
                            }
                        })
                    }));
                }
            }
        }
    }
    Ok(methods)
}

/// `method` with `set` applied to each of its members (filling what a member left at `off`).
fn with_member_defaults(method: &Method, set: impl Fn(&mut MemberSpec)) -> Method {
    let mut method = method.clone();
    method.members.iter_mut().for_each(set);
    method
}

/// How the results of `data` were made, for `results.json`.
fn provenance(data: &DataArgs, loaded: &EvalData) -> Provenance {
    let path = data.dataset.display().to_string();
    let identity = DatasetIdentity::of(path, &loaded.categories, &loaded.clouds);
    Provenance::new(std::env::args().collect(), Some(identity), data.seed)
}

/// Says where the results went, and that no plots are among them in a build without them.
pub(super) fn written(dir: &std::path::Path) {
    println!("results written to {}", dir.display());
    if !lense::eval::plot::ENABLED {
        println!("(no plots: lense was built without `--features plots`)");
    }
}

pub(super) fn load(data: &DataArgs) -> anyhow::Result<EvalData> {
    let methods = methods(data)?;
    let loaded = EvalData::load(&DataSpec {
        dataset: &data.dataset,
        methods: &methods,
        defaults: &data.defaults(),
        context: &data.context(true),
        views_per_category: data.views_per_category,
    })?;
    for warning in &loaded.warnings {
        eprintln!("lense: warning: {warning}");
    }
    Ok(loaded)
}

pub(super) fn clean_features(l: &EvalData) -> anyhow::Result<features::Computed> {
    let n: usize = l.clouds.iter().map(Vec::len).sum();
    let progress = bar((n * l.representations.len()) as u64, "features");
    let computed = features::compute(
        &l.categories,
        &l.clouds,
        &l.representations,
        OnFailure::Skip,
        &progress,
    )?;
    progress.finish_and_clear();
    if let Some(first) = &computed.first_failure {
        eprintln!(
            "lense: {} left out (features failed; first: {first})",
            super::count(computed.failures, "view", "views")
        );
    }
    eprintln!(
        "{} of {}, representations: {}",
        super::count(computed.set.len(), "view", "views"),
        super::count(computed.set.categories().len(), "category", "categories"),
        computed.set.representations().join(", ")
    );
    Ok(computed)
}

fn open_ended_cmd(args: OpenEndedArgs) -> anyhow::Result<()> {
    let loaded = load(&args.data)?;
    let set = clean_features(&loaded)?.set;
    let config = OpenEndedConfig {
        tau: args.tau,
        patience: args.patience,
        lab_window: args.lab_window,
        runs: args.runs,
        seed: args.data.seed,
        ..OpenEndedConfig::default()
    };
    let progress = bar((loaded.methods.len() * args.runs) as u64, "open-ended runs");
    let results = open_ended::run(&set, &loaded.methods, &config, &progress)?;
    progress.finish_and_clear();
    print!("{}", report::open_ended_table(&results));
    if let Some(dir) = &args.data.out {
        let plots = args.data.plot_format.into();
        let made = provenance(&args.data, &loaded);
        report::write_open_ended(dir, &set, &results, &config, plots, &made)?;
        written(dir);
    }
    Ok(())
}

fn open_set_cmd(mut args: OpenSetArgs) -> anyhow::Result<()> {
    args.data.unknown.get_or_insert(UnknownThreshold::Auto);
    let loaded = load(&args.data)?;
    let set = clean_features(&loaded)?.set;
    let config = OpenSetConfig {
        known: args.known,
        teach_views: args.teach_views,
        runs: args.runs,
        seed: args.data.seed,
    };
    let progress = bar((loaded.methods.len() * args.runs) as u64, "open-set runs");
    let results = open_set::run(&set, &loaded.methods, &config, &progress)?;
    progress.finish_and_clear();
    print!("{}", open_set::table(&results));
    if let Some(dir) = &args.data.out {
        let made = provenance(&args.data, &loaded);
        open_set::write(
            dir,
            &set,
            &results,
            &config,
            args.data.plot_format.into(),
            &made,
        )?;
        written(dir);
    }
    Ok(())
}

fn offline_cmd(args: OfflineArgs) -> anyhow::Result<()> {
    let classifier_list: Vec<Classifier> =
        args.classifiers.clone().map(|c| c.0).unwrap_or_default();
    let loaded = load(&args.data)?;
    let computed = clean_features(&loaded)?;
    let set = &computed.set;
    let config = OfflineConfig {
        folds: args.folds,
        seed: args.data.seed,
    };
    let representations: Vec<String> = set.representations().to_vec();
    let folds = args.folds as u64;
    let methods = loaded.methods.len() as u64;
    let curve = |levels: &[f64]| {
        if levels.is_empty() {
            0
        } else {
            1 + levels.len() as u64
        }
    };
    let total = folds
        * (methods
            + u64::from(args.distance_sweep) * methods * Distance::PAPER.len() as u64
            + args.category_subsets.len() as u64 * methods
            + (representations.len() * classifier_list.len()) as u64
            + methods * (curve(&args.noise) + curve(&args.downsample)));
    let progress = bar(total, "cross-validation folds");
    let mut report = OfflineReport {
        config,
        plots: args.data.plot_format.into(),
        provenance: provenance(&args.data, &loaded),
        categories: set.categories().to_vec(),
        ..OfflineReport::default()
    };
    report.methods = offline::run(set, &loaded.methods, &config, &progress)?;
    if args.distance_sweep {
        report.distance_sweep =
            offline::distance_sweep(set, &loaded.methods, Distance::PAPER, &config, &progress)?;
    }
    if !args.category_subsets.is_empty() {
        report.scalability = offline::scalability(
            set,
            &loaded.methods,
            &args.category_subsets,
            &config,
            &progress,
        )?;
    }
    if !classifier_list.is_empty() {
        let distance = loaded
            .methods
            .first()
            .and_then(|m| m.members.first())
            .map_or(Distance::Motyka, |m| m.distance);
        report.classifiers = classifiers::compare(
            set,
            &representations,
            &classifier_list,
            distance,
            &config,
            &progress,
        )?;
    }
    let perturbed =
        |kind: Perturbation, levels: &[f64]| -> anyhow::Result<Vec<(f64, FeatureSet)>> {
            levels
                .iter()
                .map(|&metres| {
                    // The reports and the noise seeds count in millimetres (to the µm).
                    let mm = (metres * 1e6).round() / 1e3;
                    let (set, failures) =
                        robustness::perturbed_set(&loaded, &computed, kind, mm, args.data.seed)?;
                    if failures > 0 {
                        eprintln!(
                            "lense: {kind:?} {mm} mm: {failures} test views have no features \
                         (counted as they fall)"
                        );
                    }
                    Ok((mm, set))
                })
                .collect()
        };
    if !args.noise.is_empty() || !args.downsample.is_empty() {
        progress.suspend(|| eprintln!("computing the features of perturbed test views"));
    }
    if !args.noise.is_empty() {
        report.noise = robustness::run(
            set,
            &perturbed(Perturbation::Noise, &args.noise)?,
            &loaded.methods,
            &config,
            &progress,
        )?;
    }
    if !args.downsample.is_empty() {
        let levels = perturbed(Perturbation::Downsampling, &args.downsample)?;
        report.downsampling = robustness::run(set, &levels, &loaded.methods, &config, &progress)?;
    }
    progress.finish_and_clear();
    print!("{}", report.tables());
    for (method, result) in loaded.methods.iter().zip(&report.methods) {
        if method.is_ensemble() {
            let names: Vec<String> = method.members.iter().map(ToString::to_string).collect();
            print!(
                "\nmembers of {}:\n{}",
                result.method,
                result.votes.table(&names)
            );
        }
    }
    if let Some(dir) = &args.data.out {
        report.write(dir)?;
        written(dir);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;
    use lense_core::geometry::views::ViewOrder;

    #[derive(Debug, Parser)]
    struct Cli {
        #[command(flatten)]
        data: DataArgs,
    }

    fn parse(extra: &[&str]) -> Result<DataArgs, clap::Error> {
        let args = ["eval", "data", "--method", "deep"].iter().chain(extra);
        Cli::try_parse_from(args).map(|c| c.data)
    }

    #[test]
    fn deep_pooling_and_view_order_are_defaults_of_deep_members() {
        let d = parse(&[]).unwrap();
        assert_eq!((d.pooling, d.view_order), (None, None));
        assert!(d.defaults().is_empty(), "the registry's defaults apply");
        let d = parse(&["--pooling", "max", "--view-order", "entropy"]).unwrap();
        assert_eq!(
            (d.pooling, d.view_order),
            (Some(Pooling::Max), Some(ViewOrder::Entropy))
        );
        assert_eq!(
            d.defaults(),
            [
                ("pooling", "max".to_string()),
                ("order", "entropy".to_string())
            ]
        );
        let d = parse(&["--pooling", "concat", "--view-order", "axes"]).unwrap();
        assert_eq!(
            d.defaults(),
            [
                ("pooling", "concat".to_string()),
                ("order", "axes".to_string())
            ]
        );
        assert!(parse(&["--pooling", "sum"]).is_err());
        assert!(parse(&["--view-order", "variance"]).is_err());
    }
}
