//! Accuracy measures: the confusion matrix with average class accuracy and instance accuracy
//! (paper §4.3.2, `../shared/spec/protocol.md` §5), and the open-ended metrics QCI, ALC, AIC, GCA and
//! APA (paper §4.6.1, spec §1.6).

use serde::{Deserialize, Serialize};

/// A confusion matrix over `n` categories: rows are true labels, columns predictions, plus a
/// per-row count of *unknown* answers.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Confusion {
    n: usize,
    counts: Vec<u64>,
    unknown: Vec<u64>,
}

impl Confusion {
    /// An empty matrix for `n` categories.
    pub fn new(n: usize) -> Self {
        Confusion {
            n,
            counts: vec![0; n * n],
            unknown: vec![0; n],
        }
    }

    /// Number of categories.
    pub fn categories(&self) -> usize {
        self.n
    }

    /// Records one prediction (`None`: *unknown*); labels out of range are ignored.
    pub fn add(&mut self, truth: usize, predicted: Option<usize>) {
        if truth >= self.n {
            return;
        }
        match predicted {
            Some(p) if p < self.n => self.counts[truth * self.n + p] += 1,
            _ => self.unknown[truth] += 1,
        }
    }

    /// Adds every count of `other` (same size) into this matrix.
    pub fn merge(&mut self, other: &Confusion) {
        if other.n == self.n {
            self.counts
                .iter_mut()
                .zip(&other.counts)
                .for_each(|(a, b)| *a += b);
            self.unknown
                .iter_mut()
                .zip(&other.unknown)
                .for_each(|(a, b)| *a += b);
        }
    }

    /// Predictions of category `truth` as `predicted`.
    pub fn get(&self, truth: usize, predicted: usize) -> u64 {
        if predicted >= self.n {
            return 0;
        }
        self.counts
            .get(truth * self.n + predicted)
            .copied()
            .unwrap_or(0)
    }

    /// Test views of category `truth` (its row sum, unknowns included).
    pub fn row_total(&self, truth: usize) -> u64 {
        let row = (0..self.n).map(|p| self.get(truth, p)).sum::<u64>();
        row + self.unknown.get(truth).copied().unwrap_or(0)
    }

    /// Number of predictions recorded.
    pub fn total(&self) -> u64 {
        (0..self.n).map(|t| self.row_total(t)).sum()
    }

    /// Instance accuracy: correct predictions / all predictions (0 when empty).
    pub fn instance_accuracy(&self) -> f64 {
        let correct: u64 = (0..self.n).map(|c| self.get(c, c)).sum();
        ratio(correct as f64, self.total() as f64)
    }

    /// Average class accuracy, paper §4.3.2: ACA = (1/K) Σ_i acc_i with acc_i = diagonal / row
    /// sum, over the K categories that have test views.
    pub fn average_class_accuracy(&self) -> f64 {
        let rows: Vec<f64> = (0..self.n)
            .filter(|&c| self.row_total(c) > 0)
            .map(|c| self.get(c, c) as f64 / self.row_total(c) as f64)
            .collect();
        ratio(rows.iter().sum(), rows.len() as f64)
    }

    /// The rows as nested vectors (for reports).
    pub fn rows(&self) -> Vec<Vec<u64>> {
        (0..self.n)
            .map(|t| (0..self.n).map(|p| self.get(t, p)).collect())
            .collect()
    }

    /// *Unknown* answers for test views of category `truth`.
    pub fn unknown(&self, truth: usize) -> u64 {
        self.unknown.get(truth).copied().unwrap_or(0)
    }

    /// Precision, recall, F1 and support of every category, as scikit-learn's
    /// `classification_report` (an undefined ratio is 0, its `zero_division` default); an
    /// *unknown* answer counts against recall only.
    pub fn per_class(&self) -> Vec<ClassScores> {
        (0..self.n)
            .map(|c| {
                let tp = self.get(c, c) as f64;
                let predicted: u64 = (0..self.n).map(|t| self.get(t, c)).sum();
                let support = self.row_total(c);
                let precision = ratio(tp, predicted as f64);
                let recall = ratio(tp, support as f64);
                ClassScores {
                    precision,
                    recall,
                    f1: ratio(2.0 * precision * recall, precision + recall),
                    support,
                }
            })
            .collect()
    }
}

/// One category's line of a classification report.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ClassScores {
    /// Correct predictions of the category / all predictions of it.
    pub precision: f64,
    /// Correct predictions of the category / its test views.
    pub recall: f64,
    /// Harmonic mean of precision and recall.
    pub f1: f64,
    /// Test views of the category.
    pub support: u64,
}

/// `num / den`, 0 when `den` is 0 (the lab code's convention for empty counts).
pub fn ratio(num: f64, den: f64) -> f64 {
    if den > 0.0 { num / den } else { 0.0 }
}

/// The five open-ended metrics of one run, or their means over runs (spec §1.6).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct OpenEndedMetrics {
    /// Question/correction iterations: classified test views.
    pub qci: f64,
    /// Categories introduced by the end of the run (the lab code's TLC; ALC is its mean).
    pub alc: f64,
    /// Stored instances per introduced category.
    pub aic: f64,
    /// Global classification accuracy: correct answers / QCI.
    pub gca: f64,
    /// Average protocol accuracy: mean of the protocol accuracies that ended each phase.
    pub apa: f64,
}

impl OpenEndedMetrics {
    /// The plain mean of each metric over `runs` (spec §1.6: summed and divided by the number
    /// of experiments); all zero when there is none.
    pub fn mean(runs: &[OpenEndedMetrics]) -> OpenEndedMetrics {
        let n = runs.len() as f64;
        let avg = |f: fn(&OpenEndedMetrics) -> f64| ratio(runs.iter().map(f).sum(), n);
        OpenEndedMetrics {
            qci: avg(|m| m.qci),
            alc: avg(|m| m.alc),
            aic: avg(|m| m.aic),
            gca: avg(|m| m.gca),
            apa: avg(|m| m.apa),
        }
    }
}

/// Mean and (population) standard deviation of `values`; (0, 0) when empty.
pub fn mean_std(values: &[f64]) -> (f64, f64) {
    let n = values.len() as f64;
    let mean = ratio(values.iter().sum(), n);
    let var = ratio(values.iter().map(|v| (v - mean) * (v - mean)).sum(), n);
    (mean, var.sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn aca_and_instance_accuracy_by_hand() {
        // Class 0: 8 views, 6 right, 2 taken for class 1 → 0.75.
        // Class 1: 2 views, 1 right, 1 unknown          → 0.5.
        // Class 2: no test views                         → left out of ACA.
        // ACA = (0.75 + 0.5) / 2 = 0.625; instance accuracy = 7 / 10 = 0.7.
        let mut c = Confusion::new(3);
        for _ in 0..6 {
            c.add(0, Some(0));
        }
        c.add(0, Some(1));
        c.add(0, Some(1));
        c.add(1, Some(1));
        c.add(1, None);
        c.add(7, Some(0)); // out of range: ignored
        assert_eq!(c.total(), 10);
        assert_eq!(c.row_total(1), 2);
        assert!((c.average_class_accuracy() - 0.625).abs() < 1e-12);
        assert!((c.instance_accuracy() - 0.7).abs() < 1e-12);
        assert_eq!(c.rows(), vec![vec![6, 2, 0], vec![0, 1, 0], vec![0, 0, 0]]);
        let mut twice = c.clone();
        twice.merge(&c);
        assert_eq!((twice.total(), twice.get(0, 1)), (20, 4));
        assert_eq!(Confusion::new(2).average_class_accuracy(), 0.0);
    }

    /// The figures scikit-learn's `classification_report` gives for
    /// y_true = [0,0,0,1,1,2], y_pred = [0,0,1,1,2,2] (plus one unknown answer for class 2,
    /// which lowers its recall only).
    #[test]
    fn per_class_scores_as_scikit_learn() {
        let mut c = Confusion::new(3);
        for (t, p) in [(0, 0), (0, 0), (0, 1), (1, 1), (1, 2), (2, 2)] {
            c.add(t, Some(p));
        }
        let s = c.per_class();
        let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
        assert!(close(s[0].precision, 1.0) && close(s[0].recall, 2.0 / 3.0));
        assert!(close(s[0].f1, 0.8));
        assert!(close(s[1].precision, 0.5) && close(s[1].recall, 0.5) && close(s[1].f1, 0.5));
        assert!(close(s[2].precision, 0.5) && close(s[2].recall, 1.0));
        assert!(close(s[2].f1, 2.0 / 3.0));
        assert_eq!(s.iter().map(|x| x.support).collect::<Vec<_>>(), [3, 2, 1]);
        c.add(2, None);
        let s = c.per_class();
        assert!(close(s[2].recall, 0.5) && close(s[2].precision, 0.5));
        assert_eq!((s[2].support, c.unknown(2)), (2, 1));
        let empty = Confusion::new(1).per_class();
        assert_eq!(
            (empty[0].precision, empty[0].f1),
            (0.0, 0.0),
            "zero_division = 0"
        );
    }

    #[test]
    fn means_over_runs() {
        let a = OpenEndedMetrics {
            qci: 10.0,
            alc: 3.0,
            aic: 4.0,
            gca: 0.8,
            apa: 0.9,
        };
        let b = OpenEndedMetrics {
            qci: 20.0,
            alc: 5.0,
            aic: 5.0,
            gca: 0.6,
            apa: 0.7,
        };
        let m = OpenEndedMetrics::mean(&[a, b]);
        assert_eq!((m.qci, m.alc, m.aic), (15.0, 4.0, 4.5));
        assert!((m.gca - 0.7).abs() < 1e-12 && (m.apa - 0.8).abs() < 1e-12);
        assert_eq!(OpenEndedMetrics::mean(&[]), OpenEndedMetrics::default());
        assert_eq!(mean_std(&[1.0, 3.0]), (2.0, 1.0));
    }
}
