//! Sharded evaluations: every `lense eval` command splits its work into *units* (one fold of
//! one method, one run of the simulated user, …), numbered in the order the single run's
//! report lists them. Shard `I/N` computes exactly the units `u` with `u mod N = I` — a
//! deterministic, disjoint and balanced split that needs nothing but the unit count — and
//! writes their outcomes with a [`Header`] saying what they are part of (the command, its
//! settings, the dataset's identity, the seed and the shard) as a partial `results.json`.
//! [`super::merge`] checks the partials belong together and aggregates all units into the
//! report a single run writes; an unsharded run is the merge of its one shard.

use super::{EvalError, Progress, plot::PlotFormat, report::Provenance};
use rayon::prelude::*;
use serde::{Deserialize, Serialize, de::DeserializeOwned};
use serde_json::Value;
use std::{fmt, str::FromStr};

/// Part `index` of `count` disjoint parts of an evaluation (`I/N` on the command line,
/// 0 ≤ I < N, so a Slurm array task passes `$SLURM_ARRAY_TASK_ID` as it is).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct Shard {
    /// Which part, from 0.
    pub index: usize,
    /// How many parts.
    pub count: usize,
}

impl Shard {
    /// The whole evaluation: one part of one.
    pub const WHOLE: Shard = Shard { index: 0, count: 1 };

    /// True when unit `unit` belongs to this shard.
    pub fn owns(self, unit: usize) -> bool {
        unit % self.count == self.index
    }

    /// True for the only shard of an unsharded run.
    pub fn is_whole(self) -> bool {
        self.count == 1
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl FromStr for Shard {
    type Err = String;
    fn from_str(text: &str) -> Result<Shard, String> {
        let (i, n) = text
            .split_once('/')
            .ok_or_else(|| format!("`{text}` is not a shard: write I/N, e.g. 0/4"))?;
        let number = |s: &str, what: &str| {
            s.trim().parse::<usize>().map_err(|_| {
                format!(
                    "`{text}`: the shard {what} `{s}` is not a whole number ≥ 0 (I/N, e.g. 0/4)"
                )
            })
        };
        let (index, count) = (number(i, "index")?, number(n, "count")?);
        if count == 0 {
            return Err(format!("`{text}`: the shard count must be at least 1"));
        }
        if index >= count {
            return Err(format!(
                "`{text}`: the shard index must be below the count (0 ≤ I < {count}; shards \
                 count from 0, as $SLURM_ARRAY_TASK_ID does)"
            ));
        }
        Ok(Shard { index, count })
    }
}

/// What a partial result is part of: shards merge only when everything but `shard` and
/// `seconds` is equal.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// The command: `offline`, `open-ended`, `open-set`, ...
    pub evaluation: String,
    /// Everything that defines the units (the command's plan: methods, folds, levels, ...).
    pub settings: Value,
    /// The version, command line, dataset identity and seed.
    pub provenance: Provenance,
    /// The files the merged plots are written as.
    pub plots: PlotFormat,
    /// Units of the whole evaluation.
    pub units: usize,
    /// This part.
    pub shard: Shard,
    /// Wall seconds this shard took (features included).
    pub seconds: f64,
}

/// One shard's outcomes: `results.json` of a sharded run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Partial {
    /// What it is part of.
    pub partial: Header,
    /// `(unit, outcome)` for every unit of the shard, in unit order.
    pub outcomes: Vec<(usize, Value)>,
}

impl Partial {
    /// Writes the partial result as `dir/results.json` (creating `dir`).
    pub fn write(&self, dir: &std::path::Path) -> Result<(), EvalError> {
        let fail = |path: &std::path::Path, e: &dyn fmt::Display| EvalError::Output {
            path: path.to_path_buf(),
            message: e.to_string(),
        };
        std::fs::create_dir_all(dir).map_err(|e| fail(dir, &e))?;
        let value = serde_json::to_value(self).map_err(|e| fail(dir, &e))?;
        super::report::write_json(&dir.join("results.json"), &value)
    }
}

/// The settings of a [`Header`]: `plan` as JSON.
pub fn settings(plan: &impl Serialize) -> Result<Value, EvalError> {
    serde_json::to_value(plan).map_err(|e| EvalError::Data(format!("unserialisable plan: {e}")))
}

/// Computes `f(unit)` for the units of `shard` among `0..units`, in parallel, advancing
/// `progress` once per unit; the outcomes in unit order.
pub fn compute<T, F>(
    units: usize,
    shard: Shard,
    progress: &dyn Progress,
    f: F,
) -> Result<Vec<(usize, Value)>, EvalError>
where
    T: Serialize,
    F: Fn(usize) -> Result<T, EvalError> + Sync,
{
    let mine: Vec<usize> = (0..units).filter(|&u| shard.owns(u)).collect();
    progress.start(mine.len() as u64);
    mine.into_par_iter()
        .map(|unit| {
            let value = serialise(unit, f(unit)?)?;
            progress.advance(1);
            Ok((unit, value))
        })
        .collect()
}

/// Like [`compute`], one unit after the other (for units that measure their own time on
/// one thread, such as a scene's segmentation).
pub fn compute_in_order<T, F>(
    units: usize,
    shard: Shard,
    progress: &dyn Progress,
    mut f: F,
) -> Result<Vec<(usize, Value)>, EvalError>
where
    T: Serialize,
    F: FnMut(usize) -> Result<T, EvalError>,
{
    let mine: Vec<usize> = (0..units).filter(|&u| shard.owns(u)).collect();
    progress.start(mine.len() as u64);
    mine.into_iter()
        .map(|unit| {
            let value = serialise(unit, f(unit)?)?;
            progress.advance(1);
            Ok((unit, value))
        })
        .collect()
}

fn serialise(unit: usize, outcome: impl Serialize) -> Result<Value, EvalError> {
    serde_json::to_value(outcome)
        .map_err(|e| EvalError::Data(format!("outcome of unit {unit} is not serialisable: {e}")))
}

/// The outcomes of every unit of an evaluation, as the merge of its shards gives them.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcomes {
    values: Vec<Value>,
}

impl Outcomes {
    /// All `units` outcomes, or the first unit missing from `outcomes`.
    pub fn new(units: usize, outcomes: Vec<(usize, Value)>) -> Result<Outcomes, usize> {
        let mut slots: Vec<Option<Value>> = vec![None; units];
        for (unit, value) in outcomes {
            if let Some(slot) = slots.get_mut(unit) {
                *slot = Some(value);
            }
        }
        let values = slots
            .into_iter()
            .enumerate()
            .map(|(u, v)| v.ok_or(u))
            .collect::<Result<_, _>>()?;
        Ok(Outcomes { values })
    }

    /// [`Outcomes::new`] for the outcomes of a whole run, where a missing unit is a bug.
    pub fn complete(units: usize, outcomes: Vec<(usize, Value)>) -> Result<Outcomes, EvalError> {
        Outcomes::new(units, outcomes)
            .map_err(|unit| EvalError::Data(format!("unit {unit} was not computed")))
    }

    /// The outcome of `unit` as a `T`.
    pub fn get<T: DeserializeOwned>(&self, unit: usize) -> Result<T, EvalError> {
        let value = self
            .values
            .get(unit)
            .ok_or_else(|| EvalError::Data(format!("no outcome of unit {unit}")))?;
        T::deserialize(value)
            .map_err(|e| EvalError::Data(format!("the outcome of unit {unit} is malformed: {e}")))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_parse_with_clear_errors() {
        assert_eq!("1/3".parse(), Ok(Shard { index: 1, count: 3 }));
        assert_eq!("0/1".parse(), Ok(Shard::WHOLE));
        let err = |s: &str| s.parse::<Shard>().unwrap_err();
        assert!(err("3/3").contains("below the count"), "{}", err("3/3"));
        assert!(err("a/2").contains("index `a`"), "{}", err("a/2"));
        assert!(err("1/b").contains("count `b`"), "{}", err("1/b"));
        assert!(err("0/0").contains("at least 1"), "{}", err("0/0"));
        assert!(err("2").contains("write I/N"), "{}", err("2"));
        assert!(err("-1/2").contains("index `-1`"), "{}", err("-1/2"));
    }

    #[test]
    fn shards_split_units_disjointly_and_completely() {
        let n = 3;
        let mut seen = vec![0; 10];
        for index in 0..n {
            let shard = Shard { index, count: n };
            for (u, s) in seen.iter_mut().enumerate() {
                *s += usize::from(shard.owns(u));
            }
        }
        assert!(seen.iter().all(|&s| s == 1), "{seen:?}");
    }

    #[test]
    fn outcomes_need_every_unit() {
        let v = |x: u32| serde_json::json!(x);
        let all = Outcomes::new(2, vec![(1, v(7)), (0, v(5))]).unwrap();
        assert_eq!(all.get::<u32>(1).unwrap(), 7);
        assert!(all.get::<String>(0).is_err());
        assert_eq!(Outcomes::new(3, vec![(0, v(1)), (2, v(1))]), Err(1));
    }
}
