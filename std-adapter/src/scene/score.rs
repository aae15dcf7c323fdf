//! Scoring a segmentation against per-point ground truth, as the PCL peer's `score.py` does
//! (`../shared/peer/pcl_tabletop/README.md` § Score): objects matched one to one, greedily
//! by IoU, accepting IoU ≥ 0.5; precision, recall and F1 of the matches; mean IoU of the
//! matched pairs; over-segmented ground-truth objects and under-segmenting predictions.

use std::collections::BTreeMap;

use serde::Serialize;

/// Ground truth of the mOSD format from a frame's `label` field (`../shared/datasets/scenes/
/// README.md`): `None` = not scored (label 0 = invalid, or a non-finite point), `Some(0)` =
/// table (labels 1–9), `Some(k)` = object k (label / 10 for labels ≥ 10; the merged object
/// level, which joins the parts of an occluded object).
pub fn mosd_truth(label: u32, finite: bool) -> Option<u32> {
    match label {
        _ if !finite => None,
        0 => None,
        1..=9 => Some(0),
        l => Some(l / 10),
    }
}

/// Scores of one scene.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct SceneScore {
    /// Ground-truth objects.
    pub n_gt: usize,
    /// Predicted objects.
    pub n_pred: usize,
    /// Matches (IoU ≥ 0.5, one to one).
    pub tp: usize,
    /// IoU of each match.
    pub ious: Vec<f64>,
    /// Ground-truth objects split into ≥ 2 predictions that each lie at least half inside
    /// it and together cover at least half of it.
    pub over: usize,
    /// Predictions covering at least half of each of ≥ 2 ground-truth objects.
    pub under: usize,
}

/// Precision, recall, F1 and mean IoU of a set of scene scores, micro-averaged.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Summary {
    /// Scenes.
    pub scenes: usize,
    /// Ground-truth objects.
    pub n_gt: usize,
    /// Predicted objects.
    pub n_pred: usize,
    /// Matches.
    pub tp: usize,
    /// tp / n_pred (0 without predictions).
    pub precision: f64,
    /// tp / n_gt (0 without ground truth).
    pub recall: f64,
    /// Harmonic mean of precision and recall.
    pub f1: f64,
    /// Mean IoU over all matched pairs.
    pub miou: f64,
    /// Over-segmented ground-truth objects.
    pub over: usize,
    /// Under-segmenting predictions.
    pub under: usize,
}

/// Point counts of a scene's ground-truth objects, its predictions and their intersections:
/// what matching and the over-/under-segmentation counts are computed from.
#[derive(Debug, Clone, Default)]
pub struct Overlaps {
    gsize: BTreeMap<u32, usize>,
    psize: BTreeMap<u32, usize>,
    inter: BTreeMap<(u32, u32), usize>,
}

impl Overlaps {
    /// Counts predictions `pred` (0 = none, k = segment k) against `truth` (`None` = not
    /// scored, 0 = background, k = object k), point by point.
    pub fn new(truth: &[Option<u32>], pred: &[u32]) -> Self {
        let mut o = Overlaps::default();
        for (t, &p) in truth.iter().zip(pred) {
            let Some(g) = *t else { continue };
            if g > 0 {
                *o.gsize.entry(g).or_default() += 1;
            }
            if p > 0 {
                *o.psize.entry(p).or_default() += 1;
            }
            if g > 0 && p > 0 {
                *o.inter.entry((g, p)).or_default() += 1;
            }
        }
        o
    }

    /// The ground-truth objects, ascending.
    pub fn objects(&self) -> impl Iterator<Item = u32> + '_ {
        self.gsize.keys().copied()
    }

    fn size(map: &BTreeMap<u32, usize>, k: u32) -> usize {
        map.get(&k).copied().unwrap_or(0)
    }

    /// The one-to-one matches `(object, prediction, IoU)`, greedily by decreasing IoU,
    /// IoU ≥ 0.5.
    pub fn matches(&self) -> Vec<(u32, u32, f64)> {
        let mut pairs: Vec<(f64, u32, u32)> = self
            .inter
            .iter()
            .map(|(&(g, p), &c)| {
                let union = Self::size(&self.gsize, g) + Self::size(&self.psize, p) - c;
                (c as f64 / union as f64, g, p)
            })
            .collect();
        pairs.sort_by(|a, b| b.partial_cmp(a).unwrap_or(std::cmp::Ordering::Equal));
        let (mut used_g, mut used_p, mut out) = (Vec::new(), Vec::new(), Vec::new());
        for (iou, g, p) in pairs {
            if iou < 0.5 {
                break;
            }
            if used_g.contains(&g) || used_p.contains(&p) {
                continue;
            }
            used_g.push(g);
            used_p.push(p);
            out.push((g, p, iou));
        }
        out
    }

    /// Whether object `g` is split into ≥ 2 predictions that each lie at least half inside
    /// it and together cover at least half of it.
    pub fn over_segmented(&self, g: u32) -> bool {
        let inside: Vec<usize> = self
            .inter
            .iter()
            .filter(|&(&(a, b), &c)| a == g && 2 * c >= Self::size(&self.psize, b))
            .map(|(_, &c)| c)
            .collect();
        inside.len() >= 2 && 2 * inside.iter().sum::<usize>() >= Self::size(&self.gsize, g)
    }

    /// Whether prediction `p` covers at least half of each of ≥ 2 ground-truth objects.
    pub fn under_segmenting(&self, p: u32) -> bool {
        self.inter
            .iter()
            .filter(|&(&(a, b), &c)| b == p && 2 * c >= Self::size(&self.gsize, a))
            .count()
            >= 2
    }

    /// Whether at least half of object `g` lies in an under-segmenting prediction.
    pub fn under_segmented(&self, g: u32) -> bool {
        self.inter.iter().any(|(&(a, b), &c)| {
            a == g && 2 * c >= Self::size(&self.gsize, g) && self.under_segmenting(b)
        })
    }
}

/// Scores predictions `pred` (0 = none, k = segment k) against `truth` (`None` = not scored,
/// 0 = background, k = object k), point by point.
pub fn score_scene(truth: &[Option<u32>], pred: &[u32]) -> SceneScore {
    let o = Overlaps::new(truth, pred);
    let ious: Vec<f64> = o.matches().into_iter().map(|m| m.2).collect();
    SceneScore {
        n_gt: o.gsize.len(),
        n_pred: o.psize.len(),
        tp: ious.len(),
        ious,
        over: o.objects().filter(|&g| o.over_segmented(g)).count(),
        under: o.psize.keys().filter(|&&p| o.under_segmenting(p)).count(),
    }
}

/// Micro-averaged summary of `scores`.
pub fn summarize<'a>(scores: impl IntoIterator<Item = &'a SceneScore>) -> Summary {
    let mut s = Summary {
        scenes: 0,
        n_gt: 0,
        n_pred: 0,
        tp: 0,
        precision: 0.0,
        recall: 0.0,
        f1: 0.0,
        miou: 0.0,
        over: 0,
        under: 0,
    };
    let mut iou_sum = 0.0;
    for r in scores {
        s.scenes += 1;
        s.n_gt += r.n_gt;
        s.n_pred += r.n_pred;
        s.tp += r.tp;
        s.over += r.over;
        s.under += r.under;
        iou_sum += r.ious.iter().sum::<f64>();
    }
    let ratio = |a: usize, b: usize| if b == 0 { 0.0 } else { a as f64 / b as f64 };
    s.precision = ratio(s.tp, s.n_pred);
    s.recall = ratio(s.tp, s.n_gt);
    s.f1 = if s.precision + s.recall > 0.0 {
        2.0 * s.precision * s.recall / (s.precision + s.recall)
    } else {
        0.0
    };
    s.miou = if s.tp == 0 {
        0.0
    } else {
        iou_sum / s.tp as f64
    };
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mosd_labels_merge_parts_and_drop_invalid() {
        assert_eq!(mosd_truth(0, true), None);
        assert_eq!(mosd_truth(25, false), None);
        assert_eq!(mosd_truth(3, true), Some(0));
        assert_eq!(mosd_truth(20, true), Some(2));
        assert_eq!(mosd_truth(21, true), Some(2));
        assert_eq!(mosd_truth(47, true), Some(4));
    }

    /// Hand-worked: GT objects 1 (4 points) and 2 (4 points), background 2 points, one
    /// unscored point. Prediction 7 = object 1 plus one background point (IoU 4/5), prediction
    /// 8 = half of object 2 (IoU 2/4 = 0.5, accepted), prediction 9 = the other half (no
    /// match left). Object 2 is over-segmented (8 and 9 lie inside it and cover it all).
    #[test]
    fn hand_worked_scene() {
        let t = |g: u32| Some(g);
        let truth = [
            t(1),
            t(1),
            t(1),
            t(1),
            t(2),
            t(2),
            t(2),
            t(2),
            t(0),
            t(0),
            None,
        ];
        let pred = [7, 7, 7, 7, 8, 8, 9, 9, 7, 0, 9];
        let s = score_scene(&truth, &pred);
        assert_eq!((s.n_gt, s.n_pred, s.tp, s.over, s.under), (2, 3, 2, 1, 0));
        assert_eq!(s.ious, vec![0.8, 0.5]);
        let sum = summarize([&s]);
        assert!((sum.precision - 2.0 / 3.0).abs() < 1e-12);
        assert_eq!(sum.recall, 1.0);
        assert!((sum.f1 - 0.8).abs() < 1e-12);
        assert!((sum.miou - 0.65).abs() < 1e-12);
        // One prediction over everything scored: it covers both objects (under-segmenting)
        // with IoU 4/10 each, so nothing matches.
        let s = score_scene(&truth, &[1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 0]);
        assert_eq!((s.tp, s.under, s.over), (0, 1, 0));
    }
}
