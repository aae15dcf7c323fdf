//! The open-ended evaluation with a simulated user (paper §4.6; `../shared/spec/protocol.md` §1, the
//! authors' teacher code): teach three views per category, ask round-robin over the known
//! categories, correct every mistake by storing the view under its true label, and introduce
//! the next category once the protocol accuracy passes τ.
//!
//! One deliberate fix: the lab code's sliding window covers the last 3n − 1 results (an
//! off-by-one, spec §1.4); here it covers 3n, and [`OpenEndedConfig::lab_window`] restores
//! the lab behaviour.

use super::{
    EvalError, FeatureSet, FeatureView, Progress, build_agent,
    method::Method,
    metrics::{OpenEndedMetrics, ratio},
    runs_plan::{RunsConfig, RunsPlan},
    shard::{Outcomes, Shard},
};
use rand::seq::SliceRandom;
use serde::{Deserialize, Serialize};

/// Settings of the simulated user (defaults: spec §1.7).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OpenEndedConfig {
    /// Protocol threshold τ: a category is learned when the protocol accuracy is > τ.
    pub tau: f64,
    /// Window factor: the protocol accuracy looks at the last `window · n` results.
    pub window: usize,
    /// Use the lab code's window of `window · n − 1` results instead.
    pub lab_window: bool,
    /// Failing window checks tolerated before the user gives up (the breakpoint).
    pub patience: usize,
    /// Views taught when a category is introduced.
    pub teach_views: usize,
    /// Independent runs (experiments), each with its own random order.
    pub runs: usize,
    /// Seed of the category and view orders.
    pub seed: u64,
}

impl Default for OpenEndedConfig {
    fn default() -> Self {
        OpenEndedConfig {
            tau: 0.67,
            window: 3,
            lab_window: false,
            patience: 100,
            teach_views: 3,
            runs: 10,
            seed: 0,
        }
    }
}

/// The order of one run: categories in introduction order, and for each category (indexed
/// as in the [`FeatureSet`]) the order in which its views are used.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Order {
    /// Category indices, first introduced first.
    pub categories: Vec<usize>,
    /// `views[c]`: view indices of category `c`, used front to back.
    pub views: Vec<Vec<usize>>,
}

impl Order {
    /// The order of the set itself: categories and views as stored.
    pub fn identity(set: &FeatureSet) -> Order {
        let n = set.categories().len();
        Order {
            categories: (0..n).collect(),
            views: (0..n).map(|c| (0..set.views(c).len()).collect()).collect(),
        }
    }

    /// `runs` random orders from one seeded generator (spec §1.1: shuffle the categories and,
    /// independently, the views of each category); every method evaluated with the same seed
    /// sees the same orders.
    pub fn random(set: &FeatureSet, runs: usize, seed: u64) -> Vec<Order> {
        let mut rng = super::rng(seed);
        (0..runs)
            .map(|_| {
                let mut order = Order::identity(set);
                order.categories.shuffle(&mut rng);
                order.views.iter_mut().for_each(|v| v.shuffle(&mut rng));
                order
            })
            .collect()
    }
}

/// Why a run ended (spec §1.5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// The last category passed τ.
    AllLearned,
    /// The protocol accuracy stayed ≤ τ for more than `patience` window checks.
    Breakpoint,
    /// A test view or a new category's teaching views were needed but none were left.
    DataExhausted,
}

/// One question/correction iteration.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Iteration {
    /// True category (index in the feature set).
    pub category: usize,
    /// Predicted category, `None` for *unknown*.
    pub predicted: Option<usize>,
    /// Whether the prediction was right (a wrong one was corrected).
    pub correct: bool,
    /// Protocol accuracy after this iteration (spec §1.4).
    pub protocol_accuracy: f64,
    /// Categories known at this point.
    pub known: usize,
}

/// A category introduction: after `after` iterations, category `category` was taught.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Introduction {
    /// Iterations done before the introduction.
    pub after: usize,
    /// The category (index in the feature set).
    pub category: usize,
}

/// Everything one run logged.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunLog {
    /// The run's metrics.
    pub metrics: OpenEndedMetrics,
    /// Why it ended.
    pub stop: StopReason,
    /// Every iteration in order.
    pub iterations: Vec<Iteration>,
    /// Every category introduction, the first two included.
    pub introductions: Vec<Introduction>,
    /// The protocol accuracies that APA averages (spec §1.5).
    pub protocol_accuracies: Vec<f64>,
    /// Global accuracy each time a category was learned: (categories known, correct / asked).
    pub gca_vs_learned: Vec<(usize, f64)>,
    /// Stored instances of each introduced category at the end (category, count), in
    /// introduction order.
    pub instances: Vec<(usize, usize)>,
}

/// All runs of one method.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MethodRuns {
    /// The method's canonical name.
    pub method: String,
    /// Means over the runs.
    pub mean: OpenEndedMetrics,
    /// One log per run, in run order.
    pub runs: Vec<RunLog>,
}

/// The protocol accuracy after `i = results.len()` iterations of a phase with `n` known
/// categories (spec §1.4): all results while i ≤ window·n, then the last window·n results
/// (window·n − 1 with `lab_window`).
pub fn protocol_accuracy(results: &[bool], n: usize, config: &OpenEndedConfig) -> f64 {
    let full = config.window.saturating_mul(n);
    let window = if results.len() <= full {
        results.len()
    } else {
        full.saturating_sub(usize::from(config.lab_window))
    };
    let recent = results
        .get(results.len().saturating_sub(window)..)
        .unwrap_or(&[]);
    ratio(
        recent.iter().filter(|&&r| r).count() as f64,
        recent.len() as f64,
    )
}

/// One run of the simulated user teaching `method` in `order`.
pub fn simulate(
    set: &FeatureSet,
    method: &Method,
    order: &Order,
    config: &OpenEndedConfig,
) -> Result<RunLog, EvalError> {
    if order.categories.len() < 2 {
        return Err(EvalError::Data(
            "the open-ended protocol needs at least 2 categories".into(),
        ));
    }
    let mut agent = build_agent(set, method)?;
    let core = |cause| EvalError::Core {
        context: format!("open-ended run of {method}"),
        cause,
    };
    let mut cursor = vec![0usize; set.categories().len()];
    let mut take = |c: usize| -> Option<&FeatureView> {
        let v = *order.views.get(c)?.get(*cursor.get(c)?)?;
        *cursor.get_mut(c)? += 1;
        set.view((c, v))
    };
    let name = |c: usize| set.categories().get(c).map_or("", String::as_str);
    let mut known: Vec<usize> = Vec::new(); // category indices in teaching order
    let mut id_to_category: Vec<Option<usize>> = Vec::new();
    let mut log = RunLog {
        metrics: OpenEndedMetrics::default(),
        stop: StopReason::AllLearned,
        iterations: Vec::new(),
        introductions: Vec::new(),
        protocol_accuracies: Vec::new(),
        gca_vs_learned: Vec::new(),
        instances: Vec::new(),
    };
    let mut correct_total = 0usize;
    'categories: for &category in &order.categories {
        let views: Option<Vec<&FeatureView>> =
            (0..config.teach_views).map(|_| take(category)).collect();
        let Some(views) = views else {
            log.stop = StopReason::DataExhausted;
            break;
        };
        let id = agent.teach(name(category), &views).map_err(core)?;
        let slot = usize::from(id.0);
        id_to_category.resize(id_to_category.len().max(slot + 1), None);
        id_to_category[slot] = Some(category);
        known.push(category);
        log.introductions.push(Introduction {
            after: log.iterations.len(),
            category,
        });
        let n = known.len();
        if n < 2 {
            continue; // the first category is taught and not tested (spec §1.2)
        }
        let mut results: Vec<bool> = Vec::new();
        let mut failures = 0usize;
        for &truth in known.iter().cycle() {
            let Some(view) = take(truth) else {
                log.stop = StopReason::DataExhausted;
                break 'categories;
            };
            let verdict = agent.ask(view).map_err(core)?.verdict;
            let predicted = verdict
                .label
                .and_then(|id| id_to_category.get(usize::from(id.0)).copied().flatten());
            let correct = predicted == Some(truth);
            if correct {
                correct_total += 1;
            } else {
                agent.correct(view, name(truth)).map_err(core)?;
            }
            results.push(correct);
            let i = results.len();
            let pa = protocol_accuracy(&results, n, config);
            log.iterations.push(Iteration {
                category: truth,
                predicted,
                correct,
                protocol_accuracy: pa,
                known: n,
            });
            if i >= n && pa > config.tau {
                log.protocol_accuracies.push(pa);
                let gca = ratio(correct_total as f64, log.iterations.len() as f64);
                log.gca_vs_learned.push((n, gca));
                continue 'categories;
            }
            if i > config.window.saturating_mul(n) {
                failures += 1;
                if failures > config.patience {
                    log.protocol_accuracies.push(pa);
                    log.stop = StopReason::Breakpoint;
                    break 'categories;
                }
            }
        }
    }
    let storage = agent
        .members()
        .0
        .first()
        .map(|m| &m.memory as &dyn lense_core::learning::memory::Storage);
    for (slot, category) in id_to_category.iter().enumerate() {
        let (Some(category), Some(storage), Ok(id)) = (category, storage, u16::try_from(slot))
        else {
            continue;
        };
        log.instances.push((
            *category,
            storage.count(lense_core::learning::labels::CategoryId(id)),
        ));
    }
    let stored: usize = log.instances.iter().map(|&(_, c)| c).sum();
    let qci = log.iterations.len() as f64;
    let tlc = known.len() as f64;
    log.metrics = OpenEndedMetrics {
        qci,
        alc: tlc,
        aic: ratio(stored as f64, tlc),
        gca: ratio(correct_total as f64, qci),
        apa: ratio(
            log.protocol_accuracies.iter().sum(),
            log.protocol_accuracies.len() as f64,
        ),
    };
    Ok(log)
}

/// Runs every method `config.runs` times, in parallel; run r of every method uses the same
/// order. `progress` advances once per finished run. The same units and aggregation as a
/// sharded run ([`OpenEndedPlan`]), as one shard.
pub fn run(
    set: &FeatureSet,
    methods: &[Method],
    config: &OpenEndedConfig,
    progress: &dyn Progress,
) -> Result<Vec<MethodRuns>, EvalError> {
    let plan = OpenEndedPlan::new(*config, set.categories().to_vec(), methods);
    let outcomes = plan.compute(set, methods, Shard::WHOLE, progress)?;
    plan.aggregate(&Outcomes::complete(plan.units(), outcomes)?)
}

impl MethodRuns {
    /// The runs `runs` of the method named `method`, with their means.
    pub fn of(method: String, runs: Vec<RunLog>) -> MethodRuns {
        let metrics: Vec<OpenEndedMetrics> = runs.iter().map(|r| r.metrics).collect();
        MethodRuns {
            method,
            mean: OpenEndedMetrics::mean(&metrics),
            runs,
        }
    }
}

/// `eval open-ended` as units ([`super::runs_plan`]): each unit's outcome is the [`RunLog`]
/// of one run of the simulated user.
pub type OpenEndedPlan = RunsPlan<OpenEndedConfig>;

impl RunsConfig for OpenEndedConfig {
    type Run = RunLog;
    type Summary = MethodRuns;

    fn runs(&self) -> usize {
        self.runs
    }

    fn seed(&self) -> u64 {
        self.seed
    }

    fn run(&self, set: &FeatureSet, method: &Method, order: &Order) -> Result<RunLog, EvalError> {
        simulate(set, method, order, self)
    }

    fn summarise(&self, method: &str, _categories: &[String], runs: Vec<RunLog>) -> MethodRuns {
        MethodRuns::of(method.to_string(), runs)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn protocol_accuracy_windows() {
        let config = OpenEndedConfig::default();
        let lab = OpenEndedConfig {
            lab_window: true,
            ..config
        };
        // n = 2: up to 6 results all count; from the 7th only the last 6 (lab: 5).
        let r = [false, false, true, true, true, true, true];
        assert!((protocol_accuracy(&r[..6], 2, &config) - 4.0 / 6.0).abs() < 1e-12);
        assert!((protocol_accuracy(&r, 2, &config) - 5.0 / 6.0).abs() < 1e-12);
        assert!((protocol_accuracy(&r, 2, &lab) - 1.0).abs() < 1e-12);
        assert_eq!(protocol_accuracy(&[], 2, &config), 0.0);
        assert_eq!(protocol_accuracy(&[false; 9], 2, &config), 0.0);
    }

    #[test]
    fn random_orders_are_seeded_permutations() {
        let set = super::super::tests::line_set(&[&[0.0, 1.0, 2.0], &[3.0], &[4.0, 5.0]]);
        let a = Order::random(&set, 3, 7);
        assert_eq!(a, Order::random(&set, 3, 7));
        assert_ne!(a, Order::random(&set, 3, 8));
        for o in &a {
            let mut cats = o.categories.clone();
            cats.sort_unstable();
            assert_eq!(cats, vec![0, 1, 2]);
            let mut views = o.views[0].clone();
            views.sort_unstable();
            assert_eq!(views, vec![0, 1, 2]);
        }
    }
}
