//! Method specifications on the command line: a single learner (`good`, `esf:motyka:3`,
//! `good(bins=15)`) or an ensemble (`ensemble:esf+good+vfh`,
//! `ensemble:esf:motyka:3+good:chi2:5`), paper §3.2. Members are
//! [`MemberSpec`]s, `representation[(key=value,...)][:distance[:k[:unknown]]]`.
//!
//! A value list is a grid: `good(bins=5|9|15)` is three methods, and
//! `ensemble:esf+good(bins=5|9)` two ensembles (every combination of the members' grids), so
//! a parameter study is one `--method`.

use super::EvalError;
pub use crate::representation::{DEFAULT_DISTANCE, DEFAULT_K, MemberDefaults, MemberSpec};
use crate::representation::{RepresentationError, split_outside_parentheses};
use lense_core::learning::{distance::Distance, ensemble::Fusion};
use std::{fmt, str::FromStr};

/// A method: one learner, or an ensemble of several whose answers are fused.
#[derive(Debug, Clone, PartialEq)]
pub struct Method {
    /// The learners; more than one makes an ensemble.
    pub members: Vec<MemberSpec>,
    /// How an ensemble combines its members' answers (`ensemble(fusion=NAME):…`; the
    /// paper's vote by default).
    pub fusion: Fusion,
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
        Method {
            members,
            fusion: self.fusion,
        }
    }

    /// Parses one method with grids into every method it stands for.
    pub fn parse_grid(s: &str) -> Result<Vec<Method>, EvalError> {
        let s = s.trim();
        let bad = |e: RepresentationError| EvalError::BadMethod {
            spec: s.to_string(),
            reason: e.to_string(),
        };
        let (fusion, ensemble) = ensemble_prefix(s).map_err(|reason| EvalError::BadMethod {
            spec: s.to_string(),
            reason,
        })?;
        let texts: Vec<&str> = match ensemble {
            Some(rest) => split_outside_parentheses(rest, '+'),
            None if split_outside_parentheses(s, '+').len() > 1 => {
                return Err(EvalError::BadMethod {
                    spec: s.to_string(),
                    reason: "several members need the `ensemble:` prefix".into(),
                });
            }
            None => vec![s],
        };
        if texts.len() > lense_core::learning::agent::MAX_MEMBERS {
            return Err(EvalError::BadMethod {
                spec: s.to_string(),
                reason: format!(
                    "at most {} members",
                    lense_core::learning::agent::MAX_MEMBERS
                ),
            });
        }
        let mut methods = vec![Method {
            members: Vec::new(),
            fusion,
        }];
        for text in texts {
            let choices = MemberSpec::parse_grid(text, &MemberDefaults::PAPER).map_err(bad)?;
            let mut next = Vec::new();
            for method in &methods {
                for member in &choices {
                    let mut m = method.clone();
                    m.members.push(member.clone());
                    next.push(m);
                }
            }
            methods = next;
        }
        Ok(methods)
    }

    /// Parses a comma-separated list of methods (`good,ensemble:esf+good+vfh`), grids
    /// expanded; commas inside a member's parameters do not separate methods.
    pub fn parse_list(list: &str) -> Result<Vec<Method>, EvalError> {
        let mut methods = Vec::new();
        for item in split_outside_parentheses(list, ',') {
            if !item.trim().is_empty() {
                methods.extend(Method::parse_grid(item)?);
            }
        }
        Ok(methods)
    }

    /// The same method with its members' representations resolved in the registry and
    /// written canonically (`good(bins=9)` is `good`).
    pub fn canonical(&self) -> Result<Method, EvalError> {
        let members = self
            .members
            .iter()
            .map(MemberSpec::canonical)
            .collect::<Result<_, _>>()
            .map_err(|e| EvalError::BadMethod {
                spec: self.name(),
                reason: e.to_string(),
            })?;
        Ok(Method {
            members,
            fusion: self.fusion,
        })
    }

    /// The same method fused by `fusion` (a single learner has nothing to fuse and is
    /// returned as it is).
    pub fn with_fusion(&self, fusion: Fusion) -> Method {
        Method {
            fusion: if self.is_ensemble() {
                fusion
            } else {
                self.fusion
            },
            ..self.clone()
        }
    }
}

/// Splits `ensemble:…` or `ensemble(fusion=NAME):…` into the fusion and the members' text
/// (`None` for a single learner).
fn ensemble_prefix(s: &str) -> Result<(Fusion, Option<&str>), String> {
    if let Some(rest) = s.strip_prefix("ensemble:") {
        return Ok((Fusion::Vote, Some(rest)));
    }
    let Some(rest) = s.strip_prefix("ensemble(") else {
        return Ok((Fusion::Vote, None));
    };
    let (inside, members) = rest
        .split_once("):")
        .ok_or("expected `ensemble(fusion=NAME):members`")?;
    let name = inside
        .trim()
        .strip_prefix("fusion=")
        .ok_or_else(|| format!("the only ensemble parameter is `fusion`, got `{inside}`"))?;
    let fusion = parse_fusion(name)?;
    Ok((fusion, Some(members)))
}

/// Parses a fusion rule's name, listing the rules when it is none of them.
pub fn parse_fusion(name: &str) -> Result<Fusion, String> {
    Fusion::from_name(name.trim()).ok_or_else(|| {
        let known: Vec<&str> = Fusion::ALL.iter().map(|f| f.name()).collect();
        format!("unknown fusion `{name}` (known: {})", known.join(", "))
    })
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let members: Vec<String> = self.members.iter().map(ToString::to_string).collect();
        if self.is_ensemble() {
            match self.fusion {
                Fusion::Vote => write!(f, "ensemble:{}", members.join("+")),
                fusion => write!(
                    f,
                    "ensemble(fusion={}):{}",
                    fusion.name(),
                    members.join("+")
                ),
            }
        } else {
            write!(f, "{}", members.join("+"))
        }
    }
}

impl FromStr for Method {
    type Err = EvalError;

    /// One method (no grid).
    fn from_str(s: &str) -> Result<Self, EvalError> {
        let mut methods = Method::parse_grid(s)?;
        match (methods.pop(), methods.is_empty()) {
            (Some(m), true) if !m.members.is_empty() => Ok(m),
            _ => Err(EvalError::BadMethod {
                spec: s.trim().to_string(),
                reason: "a grid (`a|b`) names several methods; use --method".into(),
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use lense_core::learning::unknown::UnknownThreshold;

    #[test]
    fn parses_single_and_ensemble_methods() {
        let m: Method = "good:manhattan:5".parse().unwrap();
        assert_eq!(
            m.members[0],
            MemberSpec {
                representation: "good".into(),
                distance: Distance::Manhattan,
                k: 5,
                unknown: UnknownThreshold::Off,
                quantization: lense_core::Quantization::Off,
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
            "good(bins=9",
            "good(bins)",
            "good(bins=9)x",
            "good(bins=5|9)",
        ] {
            assert!(bad.parse::<Method>().is_err(), "{bad:?} should not parse");
        }
        let nine = format!("ensemble:{}", ["good"; 9].join("+"));
        assert!(nine.parse::<Method>().is_err());
    }

    #[test]
    fn parameters_and_grids() {
        let m: Method = "vfh(radius=0.006):motyka:3".parse().unwrap();
        assert_eq!(m.members[0].representation, "vfh(radius=0.006)");
        assert_eq!(m.name(), "vfh(radius=0.006):motyka:3");
        let grid = Method::parse_list("good(bins=5|9|15)").unwrap();
        let names: Vec<String> = grid.iter().map(Method::name).collect();
        assert_eq!(
            names,
            [
                "good(bins=5):motyka:3",
                "good(bins=9):motyka:3",
                "good(bins=15):motyka:3"
            ]
        );
        let canonical: Vec<String> = grid.iter().map(|m| m.canonical().unwrap().name()).collect();
        assert_eq!(canonical[1], "good:motyka:3", "a default is not written");
        let list = Method::parse_list(
            "vfh(radius=0.006|0.01|0.03),grsd(radius=0.006|0.03,grsd_radius=0.05)",
        )
        .unwrap();
        assert_eq!(list.len(), 5);
        assert_eq!(
            list[3].name(),
            "grsd(radius=0.006,grsd_radius=0.05):motyka:3"
        );
        let ensembles = Method::parse_list("ensemble:esf+good(bins=5|9):chi2").unwrap();
        let names: Vec<String> = ensembles.iter().map(Method::name).collect();
        assert_eq!(
            names,
            [
                "ensemble:esf:motyka:3+good(bins=5):chi2:3",
                "ensemble:esf:motyka:3+good(bins=9):chi2:3"
            ]
        );
        let two_deep =
            Method::parse_list("ensemble:deep(model=a/b.toml)+deep(model=c:d.toml):cosine")
                .unwrap();
        assert_eq!(two_deep.len(), 1);
        assert_eq!(
            two_deep[0].members[1].representation, "deep(model=c:d.toml)",
            "a `:` inside the parameters does not split"
        );
        let err = Method::parse_list("good(bins=0)")
            .unwrap()
            .remove(0)
            .canonical()
            .unwrap_err()
            .to_string();
        assert!(err.contains("bins") && err.contains("1..=64"), "{err}");
        let err = "sift".parse::<Method>().unwrap().canonical().unwrap_err();
        assert!(
            err.to_string().contains("good, esf, vfh, grsd, deep"),
            "{err}"
        );
    }
}
