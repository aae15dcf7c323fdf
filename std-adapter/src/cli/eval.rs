//! `lense eval open-ended|offline DATASET --method M ...`: the paper's evaluations
//! ([`lense::eval`]) on a dataset of views. Features are computed once per view; results are
//! printed as tables and, with `--out DIR`, written as `results.json`, CSV and PNG files.

use indicatif::{ProgressBar, ProgressStyle};
use lense::{
    deep::{EmbeddingCache, Pooling},
    eval::{
        data::{DataSpec, EvalData},
        features::{self, OnFailure},
        merge::{self, Merged, Report},
        method::{MemberSpec, Method},
        offline::OfflineConfig,
        offline_plan::OfflinePlan,
        open_ended::OpenEndedConfig,
        open_set::OpenSetConfig,
        report::{DatasetIdentity, Provenance},
        robustness::{self, Perturbation},
        runs_plan::{RunsConfig, RunsPlan},
        shard::{self, Header, Partial, Shard},
    },
    representation::Context,
};
use lense_core::learning::{
    distance::Distance, ensemble::Fusion, quantize::Quantization, unknown::UnknownThreshold,
};
use std::{path::PathBuf, time::Instant};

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
    /// Combines the partial results of the shards of one evaluation (`--shard I/N --out
    /// DIR`) into the results.json, CSV files and plots a single run writes; refuses shards
    /// of different commands, datasets or seeds, and missing or duplicated shards.
    Merge(MergeArgs),
}

#[derive(Debug, clap::Args)]
struct MergeArgs {
    /// The shards' output folders (or their results.json files).
    #[arg(required = true)]
    shards: Vec<PathBuf>,
    /// Write the merged results.json, CSV files and plots into this folder.
    #[arg(long)]
    out: PathBuf,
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
    /// Read every view's features from this folder where they are, and store the ones
    /// computed (atomic writes: the shards of an evaluation may share it, also across
    /// nodes).
    #[arg(long)]
    feature_cache: Option<PathBuf>,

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
    /// protocols), `auto` or `midpoint` (calibrated from the memory) or a distance [default:
    /// off].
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

/// How an evaluation is split over the shards of a job ([`lense::eval::shard`]).
#[derive(Debug, clap::Args)]
struct ShardArgs {
    /// Compute only part I of N (0 ≤ I < N; a Slurm array task passes
    /// $SLURM_ARRAY_TASK_ID) and write its partial results.json into `--out`, for
    /// `lense eval merge` (with `--cache-only`: the features of part I of the views).
    #[arg(long)]
    shard: Option<Shard>,
    /// Only compute the features of the views of `--shard` (all views without it) into
    /// `--feature-cache`, and evaluate nothing: the pre-pass after which every shard reads
    /// every view's features from the cache.
    #[arg(long, requires = "feature_cache", conflicts_with = "out")]
    cache_only: bool,
}

#[derive(Debug, clap::Args)]
struct OpenSetArgs {
    #[command(flatten)]
    data: DataArgs,
    #[command(flatten)]
    sharding: ShardArgs,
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
    #[command(flatten)]
    sharding: ShardArgs,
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
    #[command(flatten)]
    sharding: ShardArgs,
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
        EvalCommand::Merge(a) => merge_cmd(a),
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

/// The feature cache of `--feature-cache`.
fn feature_cache(data: &DataArgs) -> anyhow::Result<Option<EmbeddingCache>> {
    Ok(match &data.feature_cache {
        Some(dir) => Some(EmbeddingCache::open(dir)?),
        None => None,
    })
}

/// With `--cache-only`, fills the feature cache with the features of the shard's views and
/// says so (true: nothing more to do).
fn cache_only(data: &DataArgs, sharding: &ShardArgs, l: &EvalData) -> anyhow::Result<bool> {
    let (true, Some(cache)) = (sharding.cache_only, feature_cache(data)?) else {
        return Ok(false);
    };
    let shard = sharding.shard();
    let progress = bar(0, "features");
    let computed = features::fill_cache(&l.clouds, &l.representations, &cache, shard, &progress)?;
    progress.finish_and_clear();
    println!(
        "shard {shard}: {} computed into {} (the others were there)",
        super::count(computed, "feature vector", "feature vectors"),
        data.feature_cache
            .as_deref()
            .unwrap_or(std::path::Path::new(""))
            .display()
    );
    Ok(true)
}

pub(super) fn clean_features(data: &DataArgs, l: &EvalData) -> anyhow::Result<features::Computed> {
    let n: usize = l.clouds.iter().map(Vec::len).sum();
    let progress = bar((n * l.representations.len()) as u64, "features");
    let computed = features::compute(
        &l.categories,
        &l.clouds,
        &l.representations,
        OnFailure::Skip,
        feature_cache(data)?.as_ref(),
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

/// What a command computed, as the shard it is (the whole evaluation without `--shard`).
pub(super) struct Computed<'a> {
    pub(super) out: Option<&'a std::path::Path>,
    pub(super) plots: lense::eval::plot::PlotFormat,
    pub(super) shard: Shard,
    pub(super) evaluation: &'static str,
    pub(super) settings: serde_json::Value,
    pub(super) provenance: Provenance,
    pub(super) units: usize,
    pub(super) outcomes: Vec<(usize, serde_json::Value)>,
    pub(super) started: Instant,
}

impl Computed<'_> {
    /// A shard writes its partial result and gives no report; a whole run is the merge of
    /// its one shard: its tables are printed and its results written to `--out`.
    pub(super) fn finish(self) -> anyhow::Result<Option<Report>> {
        let shard = self.shard;
        let partial = Partial {
            partial: Header {
                evaluation: self.evaluation.into(),
                settings: self.settings,
                provenance: self.provenance,
                plots: self.plots,
                units: self.units,
                shard,
                seconds: self.started.elapsed().as_secs_f64(),
            },
            outcomes: self.outcomes,
        };
        if !shard.is_whole() {
            let Some(dir) = self.out else {
                anyhow::bail!("--shard {shard} needs --out DIR for its partial results.json");
            };
            partial.write(dir)?;
            println!(
                "shard {shard}: {} of {} units written to {} (combine the shards with `lense \
                 eval merge`)",
                partial.outcomes.len(),
                self.units,
                dir.join("results.json").display()
            );
            return Ok(None);
        }
        let merged = merge::merge(vec![(PathBuf::from("this run"), partial)])?;
        print!("{}", merged.report.tables());
        if let Some(dir) = self.out {
            merged.report.write(dir)?;
            written(dir);
        }
        Ok(Some(merged.report))
    }
}

fn open_ended_cmd(args: OpenEndedArgs) -> anyhow::Result<()> {
    let config = OpenEndedConfig {
        tau: args.tau,
        patience: args.patience,
        lab_window: args.lab_window,
        runs: args.runs,
        seed: args.data.seed,
        ..OpenEndedConfig::default()
    };
    runs_cmd("open-ended", config, &args.data, &args.sharding)
}

/// `eval open-ended` and `eval open-set`: the seeded runs of `config` ([`RunsPlan`]) for
/// every method on the dataset, as the shard `--shard` names.
fn runs_cmd<C: RunsConfig>(
    evaluation: &'static str,
    config: C,
    data: &DataArgs,
    sharding: &ShardArgs,
) -> anyhow::Result<()> {
    let started = Instant::now();
    sharding.check(data)?;
    let loaded = load(data)?;
    if cache_only(data, sharding, &loaded)? {
        return Ok(());
    }
    let set = clean_features(data, &loaded)?.set;
    let plan = RunsPlan::new(config, set.categories().to_vec(), &loaded.methods);
    let progress = bar(0, &format!("{evaluation} runs"));
    let outcomes = plan.compute(&set, &loaded.methods, sharding.shard(), &progress)?;
    progress.finish_and_clear();
    Computed {
        out: data.out.as_deref(),
        plots: data.plot_format.into(),
        shard: sharding.shard(),
        evaluation,
        settings: shard::settings(&plan)?,
        provenance: provenance(data, &loaded),
        units: plan.units(),
        outcomes,
        started,
    }
    .finish()?;
    Ok(())
}

impl ShardArgs {
    /// The shard of `--shard`, the whole evaluation without it.
    fn shard(&self) -> Shard {
        self.shard.unwrap_or(Shard::WHOLE)
    }

    /// Refuses a shard that would have nowhere to write, before anything is read.
    fn check(&self, data: &DataArgs) -> anyhow::Result<()> {
        match (self.shard, &data.out, self.cache_only) {
            (Some(shard), None, false) if !shard.is_whole() => {
                anyhow::bail!("--shard {shard} needs --out DIR for its partial results.json")
            }
            _ => Ok(()),
        }
    }
}

fn open_set_cmd(mut args: OpenSetArgs) -> anyhow::Result<()> {
    args.data.unknown.get_or_insert(UnknownThreshold::Auto);
    let config = OpenSetConfig {
        known: args.known,
        teach_views: args.teach_views,
        runs: args.runs,
        seed: args.data.seed,
    };
    runs_cmd("open-set", config, &args.data, &args.sharding)
}

/// Levels in metres as the reports and the noise seeds count them: millimetres, to the µm.
fn millimetres(levels: &[f64]) -> Vec<f64> {
    levels.iter().map(|m| (m * 1e6).round() / 1e3).collect()
}

fn offline_cmd(args: OfflineArgs) -> anyhow::Result<()> {
    let started = Instant::now();
    args.sharding.check(&args.data)?;
    let loaded = load(&args.data)?;
    if cache_only(&args.data, &args.sharding, &loaded)? {
        return Ok(());
    }
    let computed = clean_features(&args.data, &loaded)?;
    let cache = feature_cache(&args.data)?;
    let set = &computed.set;
    let config = OfflineConfig {
        folds: args.folds,
        seed: args.data.seed,
    };
    let methods = &loaded.methods;
    let mut plan = OfflinePlan::new(config, set.categories().to_vec(), methods);
    if args.distance_sweep {
        plan = plan.with_sweep(methods, Distance::PAPER);
    }
    plan.subsets = args.category_subsets.clone();
    if let Some(list) = &args.classifiers {
        plan.classifiers = list.0.clone();
        plan.representations = set.representations().to_vec();
        let first = methods.first().and_then(|m| m.members.first());
        plan.knn_distance = first.map_or(Distance::Motyka, |m| m.distance).name().into();
    }
    plan.noise = millimetres(&args.noise);
    plan.downsampling = millimetres(&args.downsample);
    let progress = bar(0, "cross-validation folds");
    let perturbed = |kind: Perturbation, mm: f64| {
        progress.suspend(|| eprintln!("computing the features of {kind:?} {mm} mm test views"));
        let (set, failures) = robustness::perturbed_set(
            &loaded,
            &computed,
            kind,
            mm,
            args.data.seed,
            cache.as_ref(),
        )?;
        if failures > 0 {
            progress.suspend(|| {
                eprintln!(
                    "lense: {kind:?} {mm} mm: {failures} test views have no features (counted \
                     as they fall)"
                )
            });
        }
        Ok(set)
    };
    let outcomes = plan.compute(set, methods, &perturbed, args.sharding.shard(), &progress)?;
    progress.finish_and_clear();
    let report = Computed {
        out: args.data.out.as_deref(),
        plots: args.data.plot_format.into(),
        shard: args.sharding.shard(),
        evaluation: "offline",
        settings: shard::settings(&plan)?,
        provenance: provenance(&args.data, &loaded),
        units: plan.units(),
        outcomes,
        started,
    }
    .finish()?;
    if let Some(Report::Offline(report)) = report {
        for (method, result) in methods.iter().zip(&report.methods) {
            if method.is_ensemble() {
                let names: Vec<String> = method.members.iter().map(ToString::to_string).collect();
                print!(
                    "\nmembers of {}:\n{}",
                    result.method,
                    result.votes.table(&names)
                );
            }
        }
    }
    Ok(())
}

fn merge_cmd(args: MergeArgs) -> anyhow::Result<()> {
    let partials = args
        .shards
        .iter()
        .map(|p| merge::read(p))
        .collect::<Result<Vec<_>, _>>()?;
    let merged: Merged = merge::merge(partials)?;
    print!("{}", merged.report.tables());
    println!("\nshard  wall seconds  partial result");
    for s in &merged.shards {
        println!(
            "{:<5}  {:>12.3}  {}",
            s.shard.to_string(),
            s.seconds,
            s.file.display()
        );
    }
    println!("total  {:>12.3}", merged.total_seconds());
    merged.report.write(&args.out)?;
    written(&args.out);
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
