//! An ensemble member on the command line:
//! `representation[(key=value,...)][:distance[:k[:unknown[:quantization]]]]`,
//! e.g. `good(bins=15)`, `vfh(radius=0.006):motyka:3`, `deep(pooling=concat):cosine`.
//! Distance defaults to Motyka and k to 3, the paper's choices (§4.3.2), unless the command
//! gives other defaults. A value list `a|b|c` is a grid: one member per value.
//!
//! Parsing checks the syntax only: the representation is kept as text, so an evaluation over
//! precomputed features can name any representation of its feature set; [`MemberSpec::spec`]
//! resolves it in the registry.

use super::{RepresentationError, Spec, expand_grid};
use lense_core::{
    learning::distance::Distance, learning::knn::KnnParams, learning::quantize::Quantization,
    learning::unknown::UnknownThreshold,
};
use std::{fmt, str::FromStr};

/// The paper's k for every learner (§4.3.2).
pub const DEFAULT_K: usize = 3;
/// The paper's best distance function (§4.3.2).
pub const DEFAULT_DISTANCE: Distance = Distance::Motyka;

/// What a member that does not write its distance, k, unknown threshold or quantisation
/// gets.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MemberDefaults {
    /// Distance function.
    pub distance: Distance,
    /// Number of neighbours.
    pub k: usize,
    /// Unknown threshold.
    pub unknown: UnknownThreshold,
    /// How the member's memory stores its instances.
    pub quantization: Quantization,
}

impl MemberDefaults {
    /// The paper's: Motyka, k = 3, never unknown, full precision (the evaluation protocols).
    pub const PAPER: MemberDefaults = MemberDefaults {
        distance: DEFAULT_DISTANCE,
        k: DEFAULT_K,
        unknown: UnknownThreshold::Off,
        quantization: Quantization::Off,
    };
}

/// One learner: a representation with its distance function, k, unknown threshold and the
/// quantisation of its memory.
#[derive(Debug, Clone, PartialEq)]
pub struct MemberSpec {
    /// The representation, `name[(key=value,...)]`.
    pub representation: String,
    /// Distance function.
    pub distance: Distance,
    /// Number of neighbours.
    pub k: usize,
    /// When the learner answers *unknown* (`off`, `auto`, `midpoint` or a distance).
    pub unknown: UnknownThreshold,
    /// How its memory stores instances (`off`, `u16`, `u8`; `lense_core::learning::quantize`).
    pub quantization: Quantization,
}

impl MemberSpec {
    /// The k-NN settings of this learner.
    pub fn knn(&self) -> KnnParams {
        KnnParams {
            k: self.k,
            distance: self.distance,
            unknown: self.unknown,
        }
    }

    /// Parses one member with a grid (`good(bins=5|9):chi2`: two members); a fourth part sets
    /// its unknown threshold (`esf:motyka:3:auto`, `:off`, `:0.62`), a fifth the quantisation
    /// of its memory (`esf:motyka:3:off:u8`). What is not written comes from `defaults`.
    pub fn parse_grid(
        text: &str,
        defaults: &MemberDefaults,
    ) -> Result<Vec<MemberSpec>, RepresentationError> {
        let text = text.trim();
        let syntax = |reason: String| RepresentationError::Syntax {
            text: text.to_string(),
            reason,
        };
        let (representation, rest) = text.split_at(representation_end(text));
        let rest = match rest {
            "" => None,
            rest => Some(rest.strip_prefix(':').ok_or_else(|| {
                syntax(format!(
                    "expected `:distance[:k]` after the representation, got `{rest}`"
                ))
            })?),
        };
        let mut parts = rest.into_iter().flat_map(|r| r.split(':'));
        let distance = match parts.next() {
            None => defaults.distance,
            Some(name) => Distance::from_name(name.trim()).ok_or_else(|| {
                let known: Vec<&str> = Distance::ALL.iter().map(|d| d.name()).collect();
                syntax(format!(
                    "unknown distance `{name}` (known: {})",
                    known.join(", ")
                ))
            })?,
        };
        let k = match parts.next() {
            None => defaults.k,
            Some(k) => match k.trim().parse::<usize>() {
                Ok(k) if (1..=lense_core::learning::knn::MAX_K).contains(&k) => k,
                _ => {
                    return Err(syntax(format!(
                        "k must be 1..={}, got `{k}`",
                        lense_core::learning::knn::MAX_K
                    )));
                }
            },
        };
        let unknown = match parts.next() {
            None => defaults.unknown,
            Some(text) => parse_unknown(text).map_err(syntax)?,
        };
        let quantization = match parts.next() {
            None => defaults.quantization,
            Some(text) => parse_quantization(text).map_err(syntax)?,
        };
        if let Some(extra) = parts.next() {
            return Err(syntax(format!(
                "unexpected `:{extra}` after the quantisation"
            )));
        }
        Ok(expand_grid(representation)?
            .into_iter()
            .map(|representation| MemberSpec {
                representation,
                distance,
                k,
                unknown,
                quantization,
            })
            .collect())
    }

    /// The members of one memory, `+`-separated (`good+esf:chi2:1`), one value per parameter:
    /// a grid (`good(bins=5|9)`) is refused, since a memory holds one learner per member.
    /// What a member does not write comes from `defaults`. Checks the syntax only, like
    /// [`MemberSpec::parse_grid`]; building the agent resolves each in the registry.
    pub fn parse_members(
        text: &str,
        defaults: &MemberDefaults,
    ) -> Result<Vec<MemberSpec>, RepresentationError> {
        let mut members = Vec::new();
        for item in split_outside_parentheses(text, '+') {
            let mut grid = MemberSpec::parse_grid(item, defaults)?;
            match (grid.pop(), grid.is_empty()) {
                (Some(m), true) => members.push(m),
                _ => {
                    return Err(RepresentationError::Syntax {
                        text: item.trim().to_string(),
                        reason: "is a grid; a memory needs one value each".to_string(),
                    });
                }
            }
        }
        Ok(members)
    }

    /// The representation in the registry.
    pub fn spec(&self) -> Result<Spec, RepresentationError> {
        self.representation.parse()
    }

    /// The same member with its representation written canonically (`good(bins=9)` is
    /// `good`), so that equal representations have equal names.
    pub fn canonical(&self) -> Result<MemberSpec, RepresentationError> {
        Ok(MemberSpec {
            representation: self.spec()?.to_string(),
            ..self.clone()
        })
    }
}

/// Where the representation of `good(bins=9):chi2:3` ends (after `)`); a `:` inside the
/// parameters (a path) does not end it.
fn representation_end(text: &str) -> usize {
    match (text.find('('), text.find(':')) {
        (Some(open), Some(colon)) if colon < open => colon,
        (Some(open), _) => text[open..]
            .find(')')
            .map_or(text.len(), |close| open + close + 1),
        (None, Some(colon)) => colon,
        (None, None) => text.len(),
    }
}

impl fmt::Display for MemberSpec {
    /// `representation:distance:k`, then `:threshold` unless it is `off` and the memory is
    /// full precision, then `:quantization` unless it is `off`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}:{}:{}",
            self.representation,
            self.distance.name(),
            self.k
        )?;
        match (self.unknown, self.quantization) {
            (UnknownThreshold::Off, Quantization::Off) => Ok(()),
            (unknown, Quantization::Off) => write!(f, ":{}", unknown_name(unknown)),
            (unknown, q) => write!(f, ":{}:{}", unknown_name(unknown), q.name()),
        }
    }
}

/// Parses a quantisation: `off` (full precision), `u16` or `u8`.
pub fn parse_quantization(text: &str) -> Result<Quantization, String> {
    Quantization::from_name(text.trim()).ok_or_else(|| {
        format!(
            "the quantisation is `off`, `u16` or `u8`, got `{}`",
            text.trim()
        )
    })
}

/// Parses an unknown-threshold setting: `off` (never unknown), `auto` (calibrated from the
/// memory: the 95th percentile of its within-category distances, `lense_core::learning::unknown`),
/// `midpoint` (calibrated: midway between its within- and across-category distances, more
/// unknown answers) or a distance above which a view is unknown.
pub fn parse_unknown(text: &str) -> Result<UnknownThreshold, String> {
    match text.trim() {
        "off" => Ok(UnknownThreshold::Off),
        "auto" => Ok(UnknownThreshold::Auto),
        "midpoint" => Ok(UnknownThreshold::Midpoint),
        value => match value.parse::<f32>() {
            Ok(t) if t.is_finite() && t >= 0.0 => Ok(UnknownThreshold::Fixed(t)),
            _ => Err(format!(
                "the unknown threshold is `off`, `auto`, `midpoint` or a distance ≥ 0, got `{value}`"
            )),
        },
    }
}

/// The text [`parse_unknown`] reads back.
pub fn unknown_name(unknown: UnknownThreshold) -> String {
    match unknown {
        UnknownThreshold::Off => "off".into(),
        UnknownThreshold::Auto => "auto".into(),
        UnknownThreshold::Midpoint => "midpoint".into(),
        UnknownThreshold::Fixed(t) => t.to_string(),
    }
}

impl FromStr for MemberSpec {
    type Err = RepresentationError;

    /// One member (no grid), with the paper's defaults ([`MemberDefaults::PAPER`]) for what
    /// is not written.
    fn from_str(text: &str) -> Result<Self, RepresentationError> {
        let mut members = MemberSpec::parse_grid(text, &MemberDefaults::PAPER)?;
        match (members.pop(), members.is_empty()) {
            (Some(m), true) => Ok(m),
            _ => Err(RepresentationError::Syntax {
                text: text.to_string(),
                reason: "a grid (`a|b`) names several members; give one value".into(),
            }),
        }
    }
}

/// Splits `text` at every `separator` outside parentheses (`a(x=1,y=2),b` at `,`: two items).
pub fn split_outside_parentheses(text: &str, separator: char) -> Vec<&str> {
    let mut items = Vec::new();
    let (mut depth, mut start) = (0usize, 0);
    for (i, c) in text.char_indices() {
        match c {
            '(' => depth += 1,
            ')' => depth = depth.saturating_sub(1),
            c if c == separator && depth == 0 => {
                items.push(&text[start..i]);
                start = i + c.len_utf8();
            }
            _ => {}
        }
    }
    items.push(&text[start..]);
    items
}
