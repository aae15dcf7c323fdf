//! k-nearest-neighbour recognition over an instance memory (paper §3.2; `../shared/spec/protocol.md`
//! §3.3–3.4): global top-k, majority vote, ties to the label whose nearest neighbour is
//! closer, and *unknown* when nothing is close enough.

use crate::{
    Error, learning::distance::Distance, learning::labels::CategoryId, learning::memory::Storage,
};
use serde::{Deserialize, Serialize};

/// Largest k supported (neighbour lists live on the stack).
pub const MAX_K: usize = 16;

/// How one learner recognises.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct KnnParams {
    /// Number of neighbours, 1..=[`MAX_K`] (paper: 3).
    pub k: usize,
    /// The distance function.
    pub distance: Distance,
    /// Dissimilarity threshold: when the nearest stored instance is farther than this, the
    /// answer is *unknown*. `None`: never unknown while the memory holds anything.
    pub unknown_threshold: Option<f32>,
}

impl Default for KnnParams {
    fn default() -> Self {
        KnnParams {
            k: 3,
            distance: Distance::Motyka,
            unknown_threshold: None,
        }
    }
}

/// One neighbour: its category, its distance to the query and its index in the memory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Neighbour {
    /// Category of the stored instance.
    pub label: CategoryId,
    /// Distance from the query.
    pub distance: f32,
    /// Index of the instance in the memory.
    pub index: usize,
}

/// A learner's answer.
#[derive(Debug, Clone, PartialEq)]
pub struct Answer {
    /// The recognised category, `None` for *unknown*.
    pub label: Option<CategoryId>,
    /// Votes the winner got among the k neighbours (0 when unknown because empty).
    pub votes: usize,
    /// Distance of the winner's nearest neighbour (of the nearest neighbour overall when
    /// unknown; `f32::MAX` when the memory is empty).
    pub distance: f32,
    /// The k nearest neighbours, nearest first.
    pub neighbours: heapless::Vec<Neighbour, MAX_K>,
}

impl Answer {
    /// The answer of an empty memory.
    pub fn unknown() -> Self {
        Answer {
            label: None,
            votes: 0,
            distance: f32::MAX,
            neighbours: heapless::Vec::new(),
        }
    }
}

/// Recognises `query` against `memory`.
///
/// Neighbours are the global k smallest distances (an exact tie puts the later instance
/// first, as the authors' code does). The vote walks them nearest first; the first label to
/// reach the highest count wins, so a tie goes to the label whose nearest neighbour is
/// closer.
pub fn classify<S: Storage + ?Sized>(
    memory: &S,
    query: &[f32],
    params: &KnnParams,
) -> Result<Answer, Error> {
    if params.k == 0 || params.k > MAX_K {
        return Err(Error::InvalidParameter("k must be between 1 and 16"));
    }
    if query.len() != memory.dim() {
        return Err(Error::DimensionMismatch {
            expected: memory.dim(),
            got: query.len(),
        });
    }
    let mut neighbours: heapless::Vec<Neighbour, MAX_K> = heapless::Vec::new();
    for index in 0..memory.len() {
        let Some((label, features)) = memory.instance(index) else {
            continue;
        };
        let distance = params.distance.eval(query, features);
        let at = neighbours
            .iter()
            .position(|n| n.distance >= distance)
            .unwrap_or(neighbours.len());
        if at >= params.k {
            continue;
        }
        if neighbours.len() == params.k {
            neighbours.pop();
        }
        // Cannot fail: one slot was freed above when the list was full.
        neighbours
            .insert(
                at,
                Neighbour {
                    label,
                    distance,
                    index,
                },
            )
            .ok();
    }
    let Some(nearest) = neighbours.first().copied() else {
        return Ok(Answer::unknown());
    };
    if params
        .unknown_threshold
        .is_some_and(|t| nearest.distance > t)
    {
        return Ok(Answer {
            label: None,
            votes: 0,
            distance: nearest.distance,
            neighbours,
        });
    }
    let mut winner = nearest;
    let mut best_votes = 0;
    for n in &neighbours {
        let votes = neighbours.iter().filter(|m| m.label == n.label).count();
        if votes > best_votes {
            best_votes = votes;
            winner = *n;
        }
    }
    Ok(Answer {
        label: Some(winner.label),
        votes: best_votes,
        distance: winner.distance,
        neighbours,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::learning::memory::FixedMemory;

    const A: CategoryId = CategoryId(0);
    const B: CategoryId = CategoryId(1);
    const C: CategoryId = CategoryId(2);

    fn memory(items: &[(CategoryId, f32)]) -> FixedMemory<8, 1> {
        let mut m = FixedMemory::new();
        for &(l, v) in items {
            m.push(l, &[v]).unwrap();
        }
        m
    }

    fn params(k: usize) -> KnnParams {
        KnnParams {
            k,
            distance: Distance::Manhattan,
            unknown_threshold: None,
        }
    }

    #[test]
    fn majority_wins_over_nearest() {
        // Query 0: A at 0.1, B at 0.2 and 0.3 → B has 2 of 3 votes.
        let m = memory(&[(A, 0.1), (B, 0.2), (B, 0.3), (A, 5.0)]);
        let a = classify(&m, &[0.0], &params(3)).unwrap();
        assert_eq!(a.label, Some(B));
        assert_eq!(a.votes, 2);
        assert!((a.distance - 0.2).abs() < 1e-6, "winner's nearest distance");
        assert_eq!(a.neighbours.len(), 3);
    }

    #[test]
    fn tie_goes_to_label_with_closer_nearest_neighbour() {
        // k = 3 with three labels, one vote each: nearest (C at 0.05) wins.
        let m = memory(&[(A, 0.2), (B, 0.3), (C, -0.05)]);
        let a = classify(&m, &[0.0], &params(3)).unwrap();
        assert_eq!((a.label, a.votes), (Some(C), 1));
        // k = 4, two votes each: B's nearest (0.1) is closer than A's (0.2).
        let m = memory(&[(A, 0.2), (A, 0.25), (B, 0.1), (B, 0.4)]);
        let a = classify(&m, &[0.0], &params(4)).unwrap();
        assert_eq!((a.label, a.votes), (Some(B), 2));
        assert!((a.distance - 0.1).abs() < 1e-6);
    }

    #[test]
    fn exact_distance_tie_puts_later_instance_first() {
        let m = memory(&[(A, 1.0), (B, -1.0)]);
        let a = classify(&m, &[0.0], &params(1)).unwrap();
        assert_eq!(a.label, Some(B));
    }

    #[test]
    fn unknown_when_empty_or_too_far() {
        let empty: FixedMemory<8, 1> = FixedMemory::new();
        assert_eq!(
            classify(&empty, &[0.0], &params(3)).unwrap(),
            Answer::unknown()
        );
        let m = memory(&[(A, 1.0), (A, 1.5)]);
        let far = KnnParams {
            unknown_threshold: Some(0.5),
            ..params(3)
        };
        let a = classify(&m, &[0.0], &far).unwrap();
        assert_eq!(a.label, None);
        assert!((a.distance - 1.0).abs() < 1e-6);
        let near = KnnParams {
            unknown_threshold: Some(1.0),
            ..params(3)
        };
        assert_eq!(classify(&m, &[0.0], &near).unwrap().label, Some(A));
    }

    #[test]
    fn invalid_k_and_dimension_are_errors() {
        let m = memory(&[(A, 1.0)]);
        assert!(classify(&m, &[0.0], &params(0)).is_err());
        assert!(classify(&m, &[0.0], &params(MAX_K + 1)).is_err());
        assert_eq!(
            classify(&m, &[0.0, 1.0], &params(3)),
            Err(Error::DimensionMismatch {
                expected: 1,
                got: 2
            })
        );
    }

    #[test]
    fn fewer_instances_than_k() {
        let m = memory(&[(A, 1.0)]);
        let a = classify(&m, &[0.0], &params(3)).unwrap();
        assert_eq!((a.label, a.votes, a.neighbours.len()), (Some(A), 1, 1));
    }
}
