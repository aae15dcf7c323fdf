//! Combining the learners' answers (paper §3.2, Fig. "ensemble overview"): a majority vote
//! over the members' labels; a tie goes to the candidate with the smallest distance.

use crate::{learning::knn::Answer, learning::labels::CategoryId};

/// The ensemble's verdict.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Verdict {
    /// The winning category, `None` when every member answered *unknown* (or there are no
    /// members).
    pub label: Option<CategoryId>,
    /// Members that voted for the winner.
    pub votes: usize,
    /// The smallest distance reported by a member that voted for the winner.
    pub distance: f32,
}

/// Majority vote over `answers`. Members that answered *unknown* abstain. Among labels with
/// the most votes, the one with the smallest member distance wins; on an exact distance tie,
/// the label first voted for (in member order) wins.
pub fn vote(answers: &[Answer]) -> Verdict {
    let mut best = Verdict {
        label: None,
        votes: 0,
        distance: f32::MAX,
    };
    for (i, answer) in answers.iter().enumerate() {
        let Some(label) = answer.label else { continue };
        if answers.iter().take(i).any(|a| a.label == Some(label)) {
            continue; // counted with its first voter
        }
        let voters = answers.iter().filter(|a| a.label == Some(label));
        let votes = voters.clone().count();
        let distance = voters.map(|a| a.distance).fold(f32::MAX, f32::min);
        if votes > best.votes || (votes == best.votes && distance < best.distance) {
            best = Verdict {
                label: Some(label),
                votes,
                distance,
            };
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    fn answer(label: Option<u16>, distance: f32) -> Answer {
        Answer {
            label: label.map(CategoryId),
            distance,
            ..Answer::unknown()
        }
    }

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
                votes: 2,
                distance: 0.5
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
    fn unknown_members_abstain() {
        let v = vote(&[answer(None, 0.0), answer(Some(4), 0.7)]);
        assert_eq!((v.label, v.votes), (Some(CategoryId(4)), 1));
        let v = vote(&[answer(None, 0.0), answer(None, 0.1)]);
        assert_eq!(v.label, None);
        assert_eq!(vote(&[]).label, None);
    }
}
