//! One answer's shape for every program that asks the agent: `lense recognize --json`,
//! `lense scene`'s `scene.json` and the service's `/v1/recognize` and `/v1/scene` replies
//! (paper §3.2: each member answers by k-NN, the ensemble votes). [`RecognitionReport::new`]
//! is the only place a core [`Recognition`] becomes names and numbers, so a field the core
//! adds to its answer is one line here.

use super::ViewAgent;
use lense_core::learning::{agent::Recognition, labels::CategoryId};
use serde::{Deserialize, Serialize};

/// The ensemble's answer for one view, with every member's own.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RecognitionReport {
    /// The winning category, `null` for *unknown*.
    pub label: Option<String>,
    /// Members that voted for the winner.
    pub votes: usize,
    /// The smallest distance of a member that voted for the winner (`f32::MAX` when no
    /// member has an instance).
    pub distance: f32,
    /// The category the members' evidence points to, also when the answer is unknown
    /// (`null` when nothing is known).
    pub nearest: Option<String>,
    /// How far the view is, in units of the members' unknown thresholds (geometric mean over the
    /// members that have one; above 1 the answer is unknown); `null` when no member has a
    /// calibrated or fixed threshold.
    pub novelty: Option<f32>,
    /// Each member's answer, in member order.
    pub members: Vec<MemberReport>,
    /// In self-supervised mode, the category this unknown view founded.
    pub new_category: Option<String>,
}

/// One member's answer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MemberReport {
    /// The member's short label (`good`, `esf`, `deep#2`: [`super::member_labels`]).
    pub member: String,
    /// Its category, `null` for *unknown*.
    pub label: Option<String>,
    /// Votes the category got among the member's k neighbours.
    pub votes: usize,
    /// Distance of the category's nearest neighbour.
    pub distance: f32,
    /// The category of its nearest neighbours also when it answers unknown.
    pub nearest: Option<String>,
    /// The distance in units of its unknown threshold (`null` without one).
    pub novelty: Option<f32>,
}

impl RecognitionReport {
    /// The report of `recognition`, an answer of `agent`, with names for its categories.
    pub fn new(agent: &ViewAgent, recognition: &Recognition) -> Self {
        let name =
            |id: Option<CategoryId>| id.and_then(|id| agent.labels().name(id)).map(str::to_owned);
        let members =
            super::member_labels(agent.members().0.iter().map(|l| l.representation.name()));
        RecognitionReport {
            label: name(recognition.verdict.label),
            votes: recognition.verdict.votes,
            distance: recognition.verdict.distance,
            nearest: name(recognition.verdict.candidate),
            novelty: recognition.verdict.novelty,
            members: recognition
                .answers
                .iter()
                .zip(members)
                .map(|(a, member)| MemberReport {
                    member,
                    label: name(a.label),
                    votes: a.votes,
                    distance: a.distance,
                    nearest: name(a.candidate),
                    novelty: a.novelty,
                })
                .collect(),
            new_category: name(recognition.new_category),
        }
    }

    /// The answer of a memory that does not exist yet: *unknown*, no members.
    pub fn nothing_known() -> Self {
        RecognitionReport {
            label: None,
            votes: 0,
            distance: f32::MAX,
            nearest: None,
            novelty: None,
            members: Vec::new(),
            new_category: None,
        }
    }

    /// The label as printed: the category or `unknown`.
    pub fn label_or_unknown(&self) -> &str {
        self.label.as_deref().unwrap_or(crate::label_check::UNKNOWN)
    }

    /// The one-line text `lense recognize` prints after the view's name:
    /// `mug (votes 3, distance 0.1234, novelty 0.412) [good=mug (2 votes, d=0.1234), ...]`;
    /// an unknown view names its nearest category, `unknown (nearest: mug) (...)`.
    pub fn line(&self) -> String {
        let members: Vec<String> = self
            .members
            .iter()
            .map(|m| {
                format!(
                    "{}={} ({} votes, d={:.4})",
                    m.member,
                    m.label.as_deref().unwrap_or(crate::label_check::UNKNOWN),
                    m.votes,
                    m.distance
                )
            })
            .collect();
        let name = match (&self.label, &self.nearest) {
            (None, Some(nearest)) => {
                format!("{} (nearest: {nearest})", crate::label_check::UNKNOWN)
            }
            _ => self.label_or_unknown().to_owned(),
        };
        let novelty = self
            .novelty
            .map_or(String::new(), |n| format!(", novelty {n:.3}"));
        format!(
            "{name} (votes {}, distance {:.4}{novelty}) [{}]",
            self.votes,
            self.distance,
            members.join(", ")
        )
    }
}
