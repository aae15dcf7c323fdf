//! Method specifications on the command line: a single learner (`good`, `esf:motyka:3`) or an
//! ensemble (`ensemble:esf+good+vfh`, `ensemble:esf:motyka:3+good:chi2:5`), paper §3.2.
//!
//! A member is `representation[:distance[:k]]`; distance defaults to Motyka and k to 3, the
//! paper's choices (§4.3.2).

use super::EvalError;
use lense_core::{learning::distance::Distance, learning::knn::KnnParams};
use std::{fmt, str::FromStr};

/// The paper's k for every learner (§4.3.2).
pub const DEFAULT_K: usize = 3;
/// The paper's best distance function (§4.3.2).
pub const DEFAULT_DISTANCE: Distance = Distance::Motyka;

/// One learner of a method: a representation with its distance function and k.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MemberSpec {
    /// Representation name (`good`, `esf`, `vfh`, `grsd`, `deep`, ...).
    pub representation: String,
    /// Distance function.
    pub distance: Distance,
    /// Number of neighbours.
    pub k: usize,
}

impl MemberSpec {
    /// The k-NN settings of this learner (never *unknown*: the protocols always answer).
    pub fn knn(&self) -> KnnParams {
        KnnParams {
            k: self.k,
            distance: self.distance,
            unknown_threshold: None,
        }
    }
}

impl fmt::Display for MemberSpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}:{}:{}",
            self.representation,
            self.distance.name(),
            self.k
        )
    }
}

/// A method: one learner, or an ensemble of several voting together.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Method {
    /// The learners; more than one makes an ensemble.
    pub members: Vec<MemberSpec>,
}

impl Method {
    /// The canonical name, e.g. `good:motyka:3` or `ensemble:esf:motyka:3+good:motyka:3`.
    pub fn name(&self) -> String {
        self.to_string()
    }

    /// True for an ensemble of more than one learner.
    pub fn is_ensemble(&self) -> bool {
        self.members.len() > 1
    }

    /// The same method with every member using `distance` (the distance sweep).
    pub fn with_distance(&self, distance: Distance) -> Method {
        let members = self
            .members
            .iter()
            .map(|m| MemberSpec {
                distance,
                ..m.clone()
            })
            .collect();
        Method { members }
    }

    /// Parses a comma-separated list of methods (`good,ensemble:esf+good+vfh`).
    pub fn parse_list(list: &str) -> Result<Vec<Method>, EvalError> {
        list.split(',')
            .filter(|s| !s.trim().is_empty())
            .map(str::parse)
            .collect()
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let members: Vec<String> = self.members.iter().map(ToString::to_string).collect();
        if self.is_ensemble() {
            write!(f, "ensemble:{}", members.join("+"))
        } else {
            write!(f, "{}", members.join("+"))
        }
    }
}

fn parse_member(spec: &str, whole: &str) -> Result<MemberSpec, EvalError> {
    let bad = |reason: String| EvalError::BadMethod {
        spec: whole.to_string(),
        reason,
    };
    let mut parts = spec.trim().split(':');
    let representation = parts.next().unwrap_or_default().trim().to_string();
    if representation.is_empty() {
        return Err(bad("a member needs a representation name".into()));
    }
    let distance = match parts.next() {
        None => DEFAULT_DISTANCE,
        Some(name) => Distance::from_name(name.trim()).ok_or_else(|| {
            let known: Vec<&str> = Distance::ALL.iter().map(|d| d.name()).collect();
            bad(format!(
                "unknown distance `{name}` (known: {})",
                known.join(", ")
            ))
        })?,
    };
    let k = match parts.next() {
        None => DEFAULT_K,
        Some(k) => match k.trim().parse::<usize>() {
            Ok(k) if (1..=lense_core::learning::knn::MAX_K).contains(&k) => k,
            _ => {
                return Err(bad(format!(
                    "k must be 1..={}, got `{k}`",
                    lense_core::learning::knn::MAX_K
                )));
            }
        },
    };
    if let Some(extra) = parts.next() {
        return Err(bad(format!("unexpected `:{extra}` after k")));
    }
    Ok(MemberSpec {
        representation,
        distance,
        k,
    })
}

impl FromStr for Method {
    type Err = EvalError;

    fn from_str(s: &str) -> Result<Self, EvalError> {
        let s = s.trim();
        let members: Vec<MemberSpec> = match s.strip_prefix("ensemble:") {
            Some(rest) => rest
                .split('+')
                .map(|m| parse_member(m, s))
                .collect::<Result<_, _>>()?,
            None if s.contains('+') => {
                return Err(EvalError::BadMethod {
                    spec: s.to_string(),
                    reason: "several members need the `ensemble:` prefix".into(),
                });
            }
            None => vec![parse_member(s, s)?],
        };
        if members.len() > lense_core::learning::agent::MAX_MEMBERS {
            return Err(EvalError::BadMethod {
                spec: s.to_string(),
                reason: format!(
                    "at most {} members",
                    lense_core::learning::agent::MAX_MEMBERS
                ),
            });
        }
        Ok(Method { members })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_single_and_ensemble_methods() {
        let m: Method = "good:manhattan:5".parse().unwrap();
        assert_eq!(
            m.members[0],
            MemberSpec {
                representation: "good".into(),
                distance: Distance::Manhattan,
                k: 5
            }
        );
        assert!(!m.is_ensemble());
        let d: Method = "esf".parse().unwrap();
        assert_eq!(d.name(), "esf:motyka:3");
        let e: Method = "ensemble:esf+good:chi2+vfh:kl:1".parse().unwrap();
        assert_eq!(e.name(), "ensemble:esf:motyka:3+good:chi2:3+vfh:kl:1");
        assert_eq!(
            e.name().parse::<Method>().unwrap(),
            e,
            "the name parses back"
        );
        assert_eq!(
            e.with_distance(Distance::Gower).members[2].distance,
            Distance::Gower
        );
        let list = Method::parse_list("good, ensemble:esf+good").unwrap();
        assert_eq!(list.len(), 2);
    }

    #[test]
    fn rejects_bad_methods() {
        for bad in [
            "",
            "good:nope",
            "good:motyka:0",
            "good:motyka:17",
            "good:motyka:3:x",
            "esf+good",
            "ensemble:",
        ] {
            assert!(bad.parse::<Method>().is_err(), "{bad:?} should not parse");
        }
        let nine = format!("ensemble:{}", ["good"; 9].join("+"));
        assert!(nine.parse::<Method>().is_err());
    }
}
