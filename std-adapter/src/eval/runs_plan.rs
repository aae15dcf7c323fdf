//! Evaluations made of independent seeded runs of every method — `eval open-ended` and
//! `eval open-set` — as units ([`super::shard`]): unit `m · runs + r` is run `r` of method
//! `m`, whose outcome is what that run gave; run `r` of every method uses the `r`-th of the
//! seeded orders [`Order::random`] gives (spec `protocol.md` §1.1), so the methods are
//! compared on the same orders, whichever shard computed them.

use super::{
    EvalError, FeatureSet, Progress,
    method::Method,
    open_ended::Order,
    shard::{self, Outcomes, Shard},
};
use serde::{Deserialize, Serialize, de::DeserializeOwned};

/// The settings of an evaluation of seeded runs: how many runs, their seed, what one run
/// gives and what a method's runs give together. They are part of the plan a shard's header
/// holds, hence serialisable.
pub trait RunsConfig: Serialize + DeserializeOwned + Sync {
    /// What one run of one method gives: the outcome of its unit.
    type Run: Serialize + DeserializeOwned;
    /// What all runs of one method give.
    type Summary;

    /// Runs per method.
    fn runs(&self) -> usize;

    /// The seed of the orders.
    fn seed(&self) -> u64;

    /// One run of `method` on `set` in `order`.
    fn run(&self, set: &FeatureSet, method: &Method, order: &Order)
    -> Result<Self::Run, EvalError>;

    /// The summary of the runs `runs` (in run order) of the method named `method` on the
    /// categories `categories`.
    fn summarise(&self, method: &str, categories: &[String], runs: Vec<Self::Run>)
    -> Self::Summary;
}

/// Everything that defines the units of an evaluation of seeded runs: what its shards must
/// agree on (a shard's `settings`), and all a merge needs besides the outcomes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunsPlan<C> {
    /// The evaluation's settings, runs and seed included.
    pub config: C,
    /// The category names of the evaluated set.
    pub categories: Vec<String>,
    /// The methods' canonical names, in the order given.
    pub methods: Vec<String>,
}

impl<C: RunsConfig> RunsPlan<C> {
    /// The plan of `methods` with `config` on the categories `categories`.
    pub fn new(config: C, categories: Vec<String>, methods: &[Method]) -> Self {
        RunsPlan {
            config,
            categories,
            methods: methods.iter().map(Method::name).collect(),
        }
    }

    /// Units of the whole evaluation: methods × runs.
    pub fn units(&self) -> usize {
        self.methods.len() * self.config.runs()
    }

    /// Runs the units of `shard` on `set` with `methods` (the plan's, as parsed).
    pub fn compute(
        &self,
        set: &FeatureSet,
        methods: &[Method],
        shard: Shard,
        progress: &dyn Progress,
    ) -> Result<Vec<(usize, serde_json::Value)>, EvalError> {
        let runs = self.config.runs();
        let orders = Order::random(set, runs, self.config.seed());
        shard::compute(self.units(), shard, progress, |u| {
            self.config.run(set, &methods[u / runs], &orders[u % runs])
        })
    }

    /// Every method's summary from all units' `outcomes`.
    pub fn aggregate(&self, outcomes: &Outcomes) -> Result<Vec<C::Summary>, EvalError> {
        let runs = self.config.runs();
        self.methods
            .iter()
            .enumerate()
            .map(|(m, name)| {
                let outcomes = (0..runs)
                    .map(|r| outcomes.get(m * runs + r))
                    .collect::<Result<_, _>>()?;
                Ok(self.config.summarise(name, &self.categories, outcomes))
            })
            .collect()
    }
}
