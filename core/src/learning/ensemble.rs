//! Combining the learners' answers (paper §3.2, Fig. "ensemble overview").
//!
//! **Unknown.** Each member with a threshold reports its novelty (nearest distance over its
//! threshold in log space and in units of its spread, [`super::knn::Answer::novelty`]); the
//! ensemble's novelty is their geometric mean, and above 1 the object is *unknown*. With
//! `auto` thresholds a member's log novelty is its standard score on its own within-category
//! distances less [`super::unknown::WITHIN_Z`], so the ensemble answers unknown when the
//! members' *mean* standard score exceeds 1.645: members that are unsure but agree add up,
//! and one member far off (a view its representation describes badly) is tempered by the
//! others. (The median was the first rule: on the simulated restaurant set the mean ranks
//! unknown views above known ones slightly more often, AUROC 0.874 against 0.869 with 20
//! views per category, and at the `auto` bound catches more unknown views for fewer false
//! unknowns, `REPRODUCTION.md` "Open set".) Members without a threshold do not take part;
//! when none has one, the ensemble is never unknown (unless every memory is empty). When the object is known every member's candidate
//! takes part in the fusion, also a member that alone would have said unknown.
//!
//! **Fusion** ([`Fusion`]) then picks the category:
//! - `Vote`, the paper's: a majority over the members' candidates; a tie goes to the
//!   candidate with the smallest member distance, then to the label voted first.
//! - `Accuracy`: a weighted majority, each member weighted by the log-odds of its
//!   prequential accuracy on the views it was taught ([`super::unknown::Calibration`]: each
//!   teach and each correction is a question whose answer the learner saw),
//!   `w = ln((C − 1)·p / (1 − p))` for C categories, at least 0 (the weights of an optimal
//!   weighted majority of independent voters). No retraining: the counts grow with use.
//! - `Distance`: a naive-Bayes combination of the members' distances. For each category
//!   among the members' neighbours and each member, `ln(d − d₀)` of the member's nearest
//!   instance of it (a category absent from a member's neighbours counts at that member's
//!   farthest neighbour), weighted by the member's calibrated separation `(μa − μw) / σ²`
//!   (the slope of its log likelihood ratio under equal-variance normal models,
//!   [`super::unknown`]; 1 while uncalibrated); the category with the smallest weighted sum
//!   wins. A member whose distances separate its categories well counts for more, whatever
//!   the others' number.

use crate::learning::{
    agent::MAX_MEMBERS, knn::Answer, knn::MAX_K, labels::CategoryId, unknown::MIN_OFFSET,
};
use serde::{Deserialize, Serialize};

/// How the members' answers are combined into one category (module documentation).
///
/// The variant order is part of the saved format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Fusion {
    /// Majority vote (paper §3.2).
    #[default]
    Vote,
    /// Majority weighted by each member's prequential accuracy.
    Accuracy,
    /// Product of the members' calibrated, normalised distances.
    Distance,
}

impl Fusion {
    /// Every rule, in the order of the documentation.
    pub const ALL: [Fusion; 3] = [Fusion::Vote, Fusion::Accuracy, Fusion::Distance];

    /// The lower-case name used on the command line.
    pub const fn name(self) -> &'static str {
        match self {
            Fusion::Vote => "vote",
            Fusion::Accuracy => "accuracy",
            Fusion::Distance => "distance",
        }
    }

    /// The rule called `name`.
    pub fn from_name(name: &str) -> Option<Fusion> {
        Fusion::ALL.into_iter().find(|f| f.name() == name)
    }
}

/// What the fusion knows of one member besides its answer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Evidence {
    /// Its prequential accuracy, in (0, 1).
    pub accuracy: f32,
    /// Its calibrated separation (1 when uncalibrated).
    pub weight: f32,
    /// Its distance function's identical-vector value.
    pub floor: f32,
}

/// The ensemble's verdict.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Verdict {
    /// The winning category, `None` for *unknown* (no member knows anything, or the
    /// ensemble's novelty is above 1).
    pub label: Option<CategoryId>,
    /// The category the fusion picked, also when the object was then judged unknown ("looks
    /// most like"); `None` only when no member knows anything.
    pub candidate: Option<CategoryId>,
    /// Members whose candidate is the winner.
    pub votes: usize,
    /// The smallest distance reported by a member whose candidate is the winner.
    pub distance: f32,
    /// The geometric mean of the members' novelties (`None` when no member has a threshold):
    /// the ensemble's unknown score.
    pub novelty: Option<f32>,
}

/// Combines `answers` (with `evidence` for the same members, in order) by `fusion`, for an
/// agent that knows `categories` categories.
pub fn fuse(
    answers: &[Answer],
    evidence: &[Evidence],
    fusion: Fusion,
    categories: usize,
) -> Verdict {
    let novelty = mean_novelty(answers);
    let mut verdict = match fusion {
        Fusion::Vote => weighted_vote(answers, |_| 1.0),
        Fusion::Accuracy => {
            let others = categories.saturating_sub(1).max(1) as f32;
            weighted_vote(answers, |i| {
                evidence.get(i).map_or(1.0, |e| {
                    let p = e.accuracy.clamp(1e-4, 1.0 - 1e-4);
                    libm::logf(others * p / (1.0 - p)).max(0.0)
                })
            })
        }
        Fusion::Distance => distance_product(answers, evidence),
    };
    verdict.novelty = novelty;
    verdict.candidate = verdict.label;
    if novelty.is_some_and(|n| n > 1.0) {
        verdict.label = None;
    }
    verdict
}

/// The geometric mean of the members' novelties: `exp(mean ln n)`, a NaN novelty counting as
/// infinitely far and 0 (a view on a stored instance) as the smallest positive value; a
/// single novelty is returned as it is (exactly).
fn mean_novelty(answers: &[Answer]) -> Option<f32> {
    let mut sum = 0.0f32;
    let mut count = 0usize;
    let mut only = None;
    for n in answers.iter().filter_map(|a| a.novelty) {
        let n = if n.is_nan() { f32::INFINITY } else { n };
        sum += libm::logf(n.max(f32::MIN_POSITIVE));
        count += 1;
        only = Some(n);
    }
    match count {
        0 => None,
        1 => only,
        _ => Some(libm::expf(sum / count as f32)),
    }
}

/// Weighted majority over the members' candidates; among labels with the highest weight the
/// one with the smallest member distance wins, then the label voted first.
fn weighted_vote(answers: &[Answer], weight: impl Fn(usize) -> f32) -> Verdict {
    let mut best = Verdict {
        label: None,
        candidate: None,
        votes: 0,
        distance: f32::MAX,
        novelty: None,
    };
    let mut best_weight = f32::NEG_INFINITY;
    for (i, answer) in answers.iter().enumerate() {
        let Some(label) = answer.candidate else {
            continue;
        };
        if answers.iter().take(i).any(|a| a.candidate == Some(label)) {
            continue; // counted with its first voter
        }
        let voters = || {
            answers
                .iter()
                .enumerate()
                .filter(move |(_, a)| a.candidate == Some(label))
        };
        let total: f32 = voters().map(|(j, _)| weight(j)).sum();
        let votes = voters().count();
        let distance = voters().map(|(_, a)| a.distance).fold(f32::MAX, f32::min);
        if total > best_weight || (total == best_weight && distance < best.distance) {
            best_weight = total;
            best = Verdict {
                label: Some(label),
                candidate: Some(label),
                votes,
                distance,
                novelty: None,
            };
        }
    }
    best
}

/// `Fusion::Distance` (module documentation).
fn distance_product(answers: &[Answer], evidence: &[Evidence]) -> Verdict {
    let mut candidates: heapless::Vec<CategoryId, { MAX_MEMBERS * MAX_K }> = heapless::Vec::new();
    for n in answers.iter().flat_map(|a| a.neighbours.iter()) {
        if !candidates.contains(&n.label) {
            // Capacity is members × k, the most labels the neighbour lists can hold.
            candidates.push(n.label).ok();
        }
    }
    let weighted = |i: usize, d: f32| {
        let e = evidence.get(i).copied().unwrap_or(Evidence {
            accuracy: 0.5,
            weight: 1.0,
            floor: 0.0,
        });
        e.weight * libm::logf((d - e.floor).max(MIN_OFFSET))
    };
    let mut best = Verdict {
        label: None,
        candidate: None,
        votes: 0,
        distance: f32::MAX,
        novelty: None,
    };
    let mut best_score = f32::INFINITY;
    for &label in &candidates {
        let mut score = 0.0;
        for (i, a) in answers.iter().enumerate() {
            let own = a.neighbours.iter().find(|n| n.label == label);
            let Some(d) = own.or(a.neighbours.last()).map(|n| n.distance) else {
                continue; // an empty memory has no say
            };
            score += weighted(i, d);
        }
        if score < best_score {
            let voters = answers.iter().filter(|a| a.candidate == Some(label));
            best_score = score;
            best = Verdict {
                label: Some(label),
                candidate: Some(label),
                votes: voters.clone().count(),
                distance: voters.map(|a| a.distance).fold(f32::MAX, f32::min),
                novelty: None,
            };
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::learning::knn::Neighbour;

    fn answer(label: Option<u16>, distance: f32) -> Answer {
        Answer {
            label: label.map(CategoryId),
            candidate: label.map(CategoryId),
            distance,
            ..Answer::unknown()
        }
    }

    fn vote(answers: &[Answer]) -> Verdict {
        fuse(answers, &[], Fusion::Vote, 4)
    }

    const PLAIN: Evidence = Evidence {
        accuracy: 0.5,
        weight: 1.0,
        floor: 0.0,
    };

    #[test]
    fn majority_wins() {
        let v = vote(&[
            answer(Some(1), 0.9),
            answer(Some(2), 0.1),
            answer(Some(1), 0.5),
        ]);
        assert_eq!(
            v,
            Verdict {
                label: Some(CategoryId(1)),
                candidate: Some(CategoryId(1)),
                votes: 2,
                distance: 0.5,
                novelty: None,
            }
        );
    }

    #[test]
    fn tie_goes_to_smallest_distance() {
        let v = vote(&[
            answer(Some(1), 0.3),
            answer(Some(2), 0.2),
            answer(Some(3), 0.4),
        ]);
        assert_eq!(v.label, Some(CategoryId(2)));
        let v = vote(&[
            answer(Some(1), 0.3),
            answer(Some(2), 0.25),
            answer(Some(1), 0.35),
            answer(Some(2), 0.5),
        ]);
        assert_eq!(
            (v.label, v.votes, v.distance),
            (Some(CategoryId(2)), 2, 0.25)
        );
    }

    #[test]
    fn exact_tie_goes_to_the_label_voted_first() {
        let v = vote(&[answer(Some(7), 0.3), answer(Some(5), 0.3)]);
        assert_eq!((v.label, v.votes), (Some(CategoryId(7)), 1));
        let v = vote(&[answer(Some(5), 0.3), answer(Some(7), 0.3)]);
        assert_eq!(v.label, Some(CategoryId(5)));
    }

    #[test]
    fn empty_memories_abstain() {
        let v = vote(&[answer(None, 0.0), answer(Some(4), 0.7)]);
        assert_eq!((v.label, v.votes), (Some(CategoryId(4)), 1));
        let v = vote(&[answer(None, 0.0), answer(None, 0.1)]);
        assert_eq!(v.label, None);
        assert_eq!(vote(&[]).label, None);
    }

    fn novel(label: u16, distance: f32, novelty: Option<f32>) -> Answer {
        let mut a = answer(Some(label), distance);
        a.novelty = novelty;
        if novelty.is_some_and(|n| n > 1.0) {
            a.label = None;
        }
        a
    }

    #[test]
    fn the_geometric_mean_novelty_decides_unknown() {
        // Novelties 1.4, 0.6, 1.2 → (1.008)^(1/3) = 1.00266 > 1: unknown, although one member
        // knows it.
        let v = vote(&[
            novel(1, 0.3, Some(1.4)),
            novel(1, 0.2, Some(0.6)),
            novel(2, 0.4, Some(1.2)),
        ]);
        assert_eq!(v.label, None);
        assert!((v.novelty.unwrap() - 1.002_66).abs() < 1e-4);
        assert_eq!(v.candidate, Some(CategoryId(1)), "what it looks most like");
        // 1.4, 0.6, 0.9 → 0.756^(1/3) = 0.91098: known (the median, 0.9, agrees), and the
        // member that alone said unknown still votes its candidate: 1 wins 2 to 1.
        let v = vote(&[
            novel(1, 0.3, Some(1.4)),
            novel(1, 0.2, Some(0.6)),
            novel(2, 0.4, Some(0.9)),
        ]);
        assert_eq!((v.label, v.votes), (Some(CategoryId(1)), 2));
        assert!((v.novelty.unwrap() - 0.910_98).abs() < 1e-4);
        // One member far off does not decide alone: 4, 0.5, 0.25 → 0.5^(1/3) = 0.7937, known,
        // where two of three saying known is also the median's answer (0.5); but 4, 0.9, 0.8
        // → 2.88^(1/3) = 1.4227, unknown, where the median (0.9) says known: the others'
        // doubt adds up. Members without a threshold do not take part: √(0.8 · 1.4) = 1.0583.
        let v = vote(&[
            novel(1, 0.3, Some(4.0)),
            novel(1, 0.2, Some(0.5)),
            novel(1, 0.2, Some(0.25)),
        ]);
        assert_eq!(v.label, Some(CategoryId(1)));
        assert!((v.novelty.unwrap() - 0.793_70).abs() < 1e-4);
        let v = vote(&[
            novel(1, 0.3, Some(4.0)),
            novel(1, 0.2, Some(0.9)),
            novel(1, 0.2, Some(0.8)),
        ]);
        assert_eq!(v.label, None);
        assert!((v.novelty.unwrap() - 1.422_7).abs() < 1e-3);
        let v = vote(&[
            novel(1, 0.3, Some(0.8)),
            novel(1, 0.2, Some(1.4)),
            novel(1, 0.2, None),
        ]);
        assert_eq!(v.label, None);
        assert!((v.novelty.unwrap() - 1.058_30).abs() < 1e-4);
        // A view on a stored instance (novelty 0) and a NaN: finite and infinite, no NaN.
        let v = vote(&[novel(1, 0.0, Some(0.0)), novel(1, 0.0, Some(0.5))]);
        assert!(v.novelty.unwrap() < 1e-10 && v.label.is_some());
        let v = vote(&[novel(1, 0.0, Some(f32::NAN)), novel(1, 0.0, Some(0.5))]);
        assert_eq!((v.label, v.novelty), (None, Some(f32::INFINITY)));
        // One member with a threshold: its novelty exactly (no exp ∘ ln rounding).
        let v = vote(&[novel(1, 0.3, Some(31.75)), novel(1, 0.2, None)]);
        assert_eq!(v.novelty, Some(31.75));
        // No thresholds at all: never unknown.
        assert_eq!(vote(&[novel(3, 9.0, None)]).label, Some(CategoryId(3)));
    }

    #[test]
    fn accuracy_weights_let_a_strong_member_outvote_two_weak_ones() {
        // 5 categories (C − 1 = 4). Weights ln(4p / (1 − p)): p = 0.9 → ln 36 = 3.584;
        // p = 0.5 → ln 4 = 1.386 each, 2.773 together < 3.584: the strong member wins.
        let answers = [
            answer(Some(1), 0.2),
            answer(Some(2), 0.5),
            answer(Some(2), 0.6),
        ];
        let evidence = [
            Evidence {
                accuracy: 0.9,
                ..PLAIN
            },
            PLAIN,
            PLAIN,
        ];
        let v = fuse(&answers, &evidence, Fusion::Accuracy, 5);
        assert_eq!((v.label, v.votes), (Some(CategoryId(1)), 1));
        // The plain vote gives it to the two.
        assert_eq!(vote(&answers).label, Some(CategoryId(2)));
        // p = 0.7 → ln(9.33) = 2.234 < 2.773: the two agreeing members win.
        let evidence = [
            Evidence {
                accuracy: 0.7,
                ..PLAIN
            },
            PLAIN,
            PLAIN,
        ];
        let v = fuse(&answers, &evidence, Fusion::Accuracy, 5);
        assert_eq!((v.label, v.votes), (Some(CategoryId(2)), 2));
        // A member at or below chance (4p / (1 − p) ≤ 1, p ≤ 0.2) weighs nothing.
        let evidence = [
            Evidence {
                accuracy: 0.9,
                ..PLAIN
            },
            Evidence {
                accuracy: 0.2,
                ..PLAIN
            },
            Evidence {
                accuracy: 0.1,
                ..PLAIN
            },
        ];
        let v = fuse(
            &[
                answer(Some(1), 0.2),
                answer(Some(2), 0.1),
                answer(Some(2), 0.1),
            ],
            &evidence,
            Fusion::Accuracy,
            5,
        );
        assert_eq!(v.label, Some(CategoryId(1)));
    }

    fn listing(neighbours: &[(u16, f32)]) -> Answer {
        let mut a = Answer::unknown();
        for (index, &(label, distance)) in neighbours.iter().enumerate() {
            a.neighbours
                .push(Neighbour {
                    label: CategoryId(label),
                    distance,
                    index,
                })
                .unwrap();
        }
        a.candidate = a.neighbours.first().map(|n| n.label);
        a.label = a.candidate;
        a.distance = a.neighbours.first().map_or(f32::MAX, |n| n.distance);
        a
    }

    #[test]
    fn distance_fusion_weights_log_distances_by_separation() {
        // Member 0 (weight 2): A 0.1, B 0.4 (C absent: at its farthest, 0.4).
        // Member 1 (weight 1): B 0.05, C 1.0, farthest 3.0 (A absent: 3.0).
        // Scores 2·ln d0 + ln d1: A 2·ln 0.1 + ln 3 = −3.507; B 2·ln 0.4 + ln 0.05 = −4.828;
        // C 2·ln 0.4 + ln 1 = −1.833 → B.
        let evidence = [
            Evidence {
                weight: 2.0,
                ..PLAIN
            },
            PLAIN,
        ];
        let m0 = listing(&[(0, 0.1), (1, 0.4)]);
        let v = fuse(
            &[m0.clone(), listing(&[(1, 0.05), (2, 1.0), (2, 3.0)])],
            &evidence,
            Fusion::Distance,
            3,
        );
        assert_eq!(
            (v.label, v.votes, v.distance),
            (Some(CategoryId(1)), 1, 0.05)
        );
        // Member 1's B at 0.2 instead: B 2·ln 0.4 + ln 0.2 = −3.442 > A −3.507 → A; with
        // equal weights A ln 0.1 + ln 3 = −1.204 > B ln 0.4 + ln 0.2 = −2.526 → B.
        let m1 = listing(&[(1, 0.2), (2, 1.0), (2, 3.0)]);
        let v = fuse(&[m0.clone(), m1.clone()], &evidence, Fusion::Distance, 3);
        assert_eq!(v.label, Some(CategoryId(0)));
        let v = fuse(&[m0, m1], &[PLAIN, PLAIN], Fusion::Distance, 3);
        assert_eq!(v.label, Some(CategoryId(1)));
        // The floor is taken off first: Motyka-like floor 0.5, A at 0.6 vs B at 0.7.
        let motyka = [Evidence {
            floor: 0.5,
            ..PLAIN
        }];
        let v = fuse(
            &[listing(&[(0, 0.6), (1, 0.7)])],
            &motyka,
            Fusion::Distance,
            2,
        );
        assert_eq!(v.label, Some(CategoryId(0)));
    }

    #[test]
    fn fusion_names_round_trip() {
        for f in Fusion::ALL {
            assert_eq!(Fusion::from_name(f.name()), Some(f));
        }
        assert_eq!(Fusion::from_name("majority"), None);
    }
}
