//! k-nearest-neighbour recognition over an instance memory (paper §3.2; `../shared/spec/protocol.md`
//! §3.3–3.4): global top-k, majority vote, ties to the label whose nearest neighbour is
//! closer, and *unknown* when nothing is close enough ([`super::unknown`]).
//!
//! A category younger than k (fewer than k stored instances) could never win a majority
//! against an older neighbour, so the vote counts only as many neighbours as the nearest
//! neighbour's category has instances: k never exceeds the instances of the category that
//! is nearest. (The authors' code assumes every category holds ≥ k views, spec §3.3, and
//! teaches 3; with that, this is their vote unchanged.) A category founded from one view in
//! self-supervised mode is then recognised again from that view.

use crate::{
    Error,
    learning::distance::{Distance, LANES},
    learning::labels::CategoryId,
    learning::memory::Storage,
    learning::quantize::Features,
    learning::unknown::{Calibration, Threshold, UnknownThreshold},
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
    /// When the answer is *unknown*: never, beyond a fixed distance, or beyond the threshold
    /// calibrated from the memory.
    pub unknown: UnknownThreshold,
}

impl Default for KnnParams {
    fn default() -> Self {
        KnnParams {
            k: 3,
            distance: Distance::Motyka,
            unknown: UnknownThreshold::Off,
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
    /// The recognised category, `None` for *unknown* (empty memory, or the nearest instance
    /// beyond the threshold).
    pub label: Option<CategoryId>,
    /// The category the neighbours vote for, threshold or not (`None` only when the memory
    /// is empty); the ensemble uses it when it judges the object known.
    pub candidate: Option<CategoryId>,
    /// Votes the candidate got among the neighbours counted (0 when the memory is empty).
    pub votes: usize,
    /// Distance of the candidate's nearest neighbour (`f32::MAX` when the memory is empty).
    pub distance: f32,
    /// How far the nearest instance is from the threshold, `((d − d₀) / (t − d₀))^(1/σ)` in
    /// the threshold's log scale σ ([`Threshold::novelty`]: the within spread for `auto`, 1
    /// for a fixed threshold); above 1 is unknown. `None` without a threshold.
    pub novelty: Option<f32>,
    /// The k nearest neighbours, nearest first.
    pub neighbours: heapless::Vec<Neighbour, MAX_K>,
}

impl Answer {
    /// The answer of an empty memory.
    pub fn unknown() -> Self {
        Answer {
            label: None,
            candidate: None,
            votes: 0,
            distance: f32::MAX,
            novelty: None,
            neighbours: heapless::Vec::new(),
        }
    }
}

/// Recognises `query` against `memory`, with the unknown threshold of `params` resolved
/// against the learner's `calibration`.
///
/// Neighbours are the global k smallest distances (an exact tie puts the later instance
/// first, as the authors' code does). The vote walks them nearest first, counting no more
/// of them than the nearest neighbour's category has instances (module documentation); the
/// first label to reach the highest count wins, so a tie goes to the label whose nearest
/// neighbour is closer.
pub fn classify<S: Storage + ?Sized>(
    memory: &S,
    query: &[f32],
    params: &KnnParams,
    calibration: &Calibration,
) -> Result<Answer, Error> {
    let threshold = params.unknown.resolve(calibration, params.distance);
    classify_first(memory, memory.len(), query, params, threshold)
}

/// [`classify`] against the first `first` instances of `memory` only, with the threshold
/// already resolved (the calibration replays a memory in insertion order).
pub(crate) fn classify_first<S: Storage + ?Sized>(
    memory: &S,
    first: usize,
    query: &[f32],
    params: &KnnParams,
    threshold: Option<Threshold>,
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
    let first = first.min(memory.len());
    let mut neighbours: heapless::Vec<Neighbour, MAX_K> = heapless::Vec::new();
    // Nearest first; of equal distances the later instance first (the scan's order is not
    // the memory's).
    let mut offer = |label, distance, index| {
        let at = neighbours
            .iter()
            .position(|n| n.distance > distance || (n.distance == distance && n.index < index))
            .unwrap_or(neighbours.len());
        if at >= params.k {
            return;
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
    };
    for_each_distance(
        memory,
        first,
        Features::F32(query),
        params.distance,
        |index, label, distance| offer(label, distance, index),
    );
    let Some(nearest) = neighbours.first().copied() else {
        return Ok(Answer::unknown());
    };
    let young = memory.count_before(nearest.label, first);
    let counted = neighbours
        .get(..young.clamp(1, neighbours.len()))
        .unwrap_or_default();
    let mut winner = nearest;
    let mut best_votes = 0;
    for n in counted {
        let votes = counted.iter().filter(|m| m.label == n.label).count();
        if votes > best_votes {
            best_votes = votes;
            winner = *n;
        }
    }
    let novelty = threshold.map(|t| t.novelty(nearest.distance));
    let known = threshold.is_none_or(|t| nearest.distance <= t.distance);
    Ok(Answer {
        label: known.then_some(winner.label),
        candidate: Some(winner.label),
        votes: best_votes,
        distance: winner.distance,
        novelty,
        neighbours,
    })
}

/// Calls `visit(index, label, distance)` once for each of the instances `0..first` of
/// `memory`, with its distance from `query`, in no fixed order. A full-precision query meets
/// [`LANES`] instances at a time ([`Distance::between_lanes`], the same distances to the bit
/// as one by one), one from each quarter of the range, so every lane reads on through
/// consecutive instances: four long streams of memory, where four neighbours at a time
/// would start four new ones every few kilobytes (ESF's scan of 10 000 instances, out of
/// cache, took 2.5 times as long so). The last instances (fewer than [`LANES`]) come one by
/// one. The k-NN scan and the calibration's leave-one-out pass both walk a memory so.
pub(crate) fn for_each_distance<S: Storage + ?Sized>(
    memory: &S,
    first: usize,
    query: Features<'_>,
    distance: Distance,
    mut visit: impl FnMut(usize, CategoryId, f32),
) {
    // One instance alone (a quantised query, or the last few).
    let one = |index: usize, visit: &mut dyn FnMut(usize, CategoryId, f32)| {
        if let Some((label, features)) = memory.instance(index) {
            visit(index, label, distance.between(query, features));
        }
    };
    let Features::F32(q) = query else {
        (0..first).for_each(|index| one(index, &mut visit));
        return;
    };
    let quarter = first / LANES;
    for i in 0..quarter {
        let lane = |j: usize| i + j * quarter;
        let Some(block) = memory.lanes(i, quarter) else {
            (0..LANES).for_each(|j| one(lane(j), &mut visit));
            continue;
        };
        let distances = distance.between_lanes(q, block.map(|(_, f)| f));
        for (j, ((label, _), d)) in block.into_iter().zip(distances).enumerate() {
            visit(lane(j), label, d);
        }
    }
    (quarter * LANES..first).for_each(|index| one(index, &mut visit));
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::learning::memory::FixedMemory;

    const A: CategoryId = CategoryId(0);
    const B: CategoryId = CategoryId(1);
    const C: CategoryId = CategoryId(2);
    const NONE: Calibration = Calibration::new();

    fn memory(items: &[(CategoryId, f32)]) -> FixedMemory<8, 1> {
        let mut m = FixedMemory::new();
        for &(l, v) in items {
            m.push(l, &[v]).unwrap();
        }
        m
    }

    /// The scan compares four instances at a time; a memory whose length is no multiple of
    /// four, with exact ties, gives the neighbours of a one-by-one scan (the later of two
    /// equal instances first).
    #[test]
    fn lane_scan_finds_the_neighbours_of_a_one_by_one_scan() {
        let mut m: FixedMemory<16, 3> = FixedMemory::new();
        let stored: [[f32; 3]; 13] = [
            [0.1, 0.2, 0.7],
            [0.3, 0.3, 0.4],
            [0.2, 0.2, 0.6],
            [0.1, 0.2, 0.7],
            [0.6, 0.1, 0.3],
            [0.3, 0.3, 0.4],
            [0.0, 0.5, 0.5],
            [0.2, 0.1, 0.7],
            [0.9, 0.0, 0.1],
            [0.2, 0.2, 0.6],
            [0.1, 0.2, 0.7],
            [0.4, 0.4, 0.2],
            [0.25, 0.25, 0.5],
        ];
        for (i, v) in stored.iter().enumerate() {
            m.push(CategoryId((i % 3) as u16), v).unwrap();
        }
        let query = [0.15, 0.2, 0.65];
        for distance in [Distance::Motyka, Distance::Manhattan, Distance::Cosine] {
            let mut expected: std::vec::Vec<(f32, usize)> = stored
                .iter()
                .enumerate()
                .map(|(i, v)| (distance.eval(&query, v), i))
                .collect();
            expected.sort_by(|a, b| a.0.total_cmp(&b.0).then(b.1.cmp(&a.1)));
            for k in 1..=5 {
                let p = KnnParams {
                    k,
                    distance,
                    unknown: UnknownThreshold::Off,
                };
                let answer = classify(&m, &query, &p, &NONE).unwrap();
                let got: std::vec::Vec<(f32, usize)> = answer
                    .neighbours
                    .iter()
                    .map(|n| (n.distance, n.index))
                    .collect();
                assert_eq!(got, expected[..k], "{distance:?} k = {k}");
                for n in &answer.neighbours {
                    assert_eq!(n.label, CategoryId((n.index % 3) as u16));
                }
            }
        }
    }

    fn params(k: usize) -> KnnParams {
        KnnParams {
            k,
            distance: Distance::Manhattan,
            unknown: UnknownThreshold::Off,
        }
    }

    #[test]
    fn majority_wins_over_nearest() {
        // Query 0: A at 0.1, B at 0.2 and 0.3 → B has 2 of 3 votes (A has 3 instances).
        let m = memory(&[(A, 0.1), (B, 0.2), (B, 0.3), (A, 5.0), (A, 6.0)]);
        let a = classify(&m, &[0.0], &params(3), &NONE).unwrap();
        assert_eq!(a.label, Some(B));
        assert_eq!(a.votes, 2);
        assert!((a.distance - 0.2).abs() < 1e-6, "winner's nearest distance");
        assert_eq!(a.neighbours.len(), 3);
    }

    #[test]
    fn tie_goes_to_label_with_closer_nearest_neighbour() {
        // k = 3 with three labels, one vote each: nearest (C at 0.05) wins.
        let m = memory(&[(A, 0.2), (B, 0.3), (C, -0.05)]);
        let a = classify(&m, &[0.0], &params(3), &NONE).unwrap();
        assert_eq!((a.label, a.votes), (Some(C), 1));
        // k = 4, two votes each: B's nearest (0.1) is closer than A's (0.2).
        let m = memory(&[
            (A, 0.2),
            (A, 0.25),
            (B, 0.1),
            (B, 0.4),
            (A, 9.0),
            (A, 9.5),
            (B, 9.0),
            (B, 9.5),
        ]);
        let a = classify(&m, &[0.0], &params(4), &NONE).unwrap();
        assert_eq!((a.label, a.votes), (Some(B), 2));
        assert!((a.distance - 0.1).abs() < 1e-6);
    }

    #[test]
    fn a_category_younger_than_k_is_not_outvoted_when_nearest() {
        // k = 3. A (one instance) at 0.1 is nearest; B at 0.2 and 0.3 would win 2 to 1, but
        // only as many neighbours as A has instances are counted: A wins with 1 vote.
        let m = memory(&[(A, 0.1), (B, 0.2), (B, 0.3), (B, 4.0)]);
        let a = classify(&m, &[0.0], &params(3), &NONE).unwrap();
        assert_eq!((a.label, a.votes), (Some(A), 1));
        assert_eq!(a.neighbours.len(), 3, "all k neighbours are still reported");
        // Two instances of A: the two nearest are counted, A 0.1 and B 0.2 tie 1–1 and the
        // nearer (A) wins.
        let m = memory(&[(A, 0.1), (B, 0.2), (B, 0.3), (A, 4.0)]);
        let a = classify(&m, &[0.0], &params(3), &NONE).unwrap();
        assert_eq!((a.label, a.votes), (Some(A), 1));
        // The young category only matters when nearest: B (old) nearest, A (one instance)
        // second, B third → B with 2 votes.
        let m = memory(&[(B, 0.1), (A, 0.2), (B, 0.3), (B, 4.0)]);
        let a = classify(&m, &[0.0], &params(3), &NONE).unwrap();
        assert_eq!((a.label, a.votes), (Some(B), 2));
    }

    #[test]
    fn novelty_is_the_nearest_distance_in_threshold_units() {
        // Manhattan, floor 0: nearest 1.0, threshold 0.5 → novelty 2 (unknown), candidate A.
        let m = memory(&[(A, 1.0), (A, 1.5), (A, 3.0)]);
        let far = KnnParams {
            unknown: UnknownThreshold::Fixed(0.5),
            ..params(3)
        };
        let a = classify(&m, &[0.0], &far, &NONE).unwrap();
        assert_eq!((a.label, a.candidate, a.votes), (None, Some(A), 3));
        assert!((a.novelty.unwrap() - 2.0).abs() < 1e-6);
        // Motyka's floor is 0.5: 1-d vectors 1 and 3 give max/sum = 0.75, threshold 0.625 →
        // (0.75 − 0.5) / (0.625 − 0.5) = 2.
        let m = memory(&[(A, 3.0)]);
        let motyka = KnnParams {
            k: 1,
            distance: Distance::Motyka,
            unknown: UnknownThreshold::Fixed(0.625),
        };
        let a = classify(&m, &[1.0], &motyka, &NONE).unwrap();
        assert!((a.novelty.unwrap() - 2.0).abs() < 1e-5);
        assert_eq!(a.label, None);
        // Without a threshold there is no novelty, and Auto without evidence is Off.
        let auto = KnnParams {
            unknown: UnknownThreshold::Auto,
            ..params(3)
        };
        let a = classify(&m, &[1.0], &auto, &NONE).unwrap();
        assert_eq!((a.label, a.novelty), (Some(A), None));
    }

    #[test]
    fn exact_distance_tie_puts_later_instance_first() {
        let m = memory(&[(A, 1.0), (B, -1.0)]);
        let a = classify(&m, &[0.0], &params(1), &NONE).unwrap();
        assert_eq!(a.label, Some(B));
    }

    #[test]
    fn unknown_when_empty_or_too_far() {
        let empty: FixedMemory<8, 1> = FixedMemory::new();
        assert_eq!(
            classify(&empty, &[0.0], &params(3), &NONE).unwrap(),
            Answer::unknown()
        );
        let m = memory(&[(A, 1.0), (A, 1.5)]);
        let far = KnnParams {
            unknown: UnknownThreshold::Fixed(0.5),
            ..params(3)
        };
        let a = classify(&m, &[0.0], &far, &NONE).unwrap();
        assert_eq!(a.label, None);
        assert!((a.distance - 1.0).abs() < 1e-6);
        let near = KnnParams {
            unknown: UnknownThreshold::Fixed(1.0),
            ..params(3)
        };
        assert_eq!(classify(&m, &[0.0], &near, &NONE).unwrap().label, Some(A));
    }

    #[test]
    fn invalid_k_and_dimension_are_errors() {
        let m = memory(&[(A, 1.0)]);
        assert!(classify(&m, &[0.0], &params(0), &NONE).is_err());
        assert!(classify(&m, &[0.0], &params(MAX_K + 1), &NONE).is_err());
        assert_eq!(
            classify(&m, &[0.0, 1.0], &params(3), &NONE),
            Err(Error::DimensionMismatch {
                expected: 1,
                got: 2
            })
        );
    }

    #[test]
    fn fewer_instances_than_k() {
        let m = memory(&[(A, 1.0)]);
        let a = classify(&m, &[0.0], &params(3), &NONE).unwrap();
        assert_eq!((a.label, a.votes, a.neighbours.len()), (Some(A), 1, 1));
    }
}
