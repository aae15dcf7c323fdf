//! What an ensemble's members said when it answered (issue "an ensemble that never loses to
//! its best member"; paper §3.2's claim that the ensemble beats its members): per member how
//! often its own candidate was right, and right when the ensemble was wrong, and the oracle
//! accuracy (some member right), so that a fusion rule's loss can be told apart from the
//! members' shared mistakes.

use serde::{Deserialize, Serialize};

/// Counts over the test questions of one method.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct VoteAnalysis {
    /// Questions asked.
    pub questions: u64,
    /// Answered right by the ensemble.
    pub ensemble_right: u64,
    /// Some member's candidate was right (the oracle).
    pub oracle_right: u64,
    /// Per member, in member order: its candidate right.
    pub member_right: Vec<u64>,
    /// Per member: its candidate right while the ensemble was wrong.
    pub member_right_when_ensemble_wrong: Vec<u64>,
}

impl VoteAnalysis {
    /// No question yet, for `members` members.
    pub fn new(members: usize) -> Self {
        VoteAnalysis {
            member_right: vec![0; members],
            member_right_when_ensemble_wrong: vec![0; members],
            ..VoteAnalysis::default()
        }
    }

    /// Records one question: the ensemble right or not, and each member's candidate right.
    pub fn add(&mut self, ensemble_right: bool, members_right: &[bool]) {
        self.questions += 1;
        self.ensemble_right += u64::from(ensemble_right);
        self.oracle_right += u64::from(members_right.iter().any(|&r| r));
        for (i, &right) in members_right.iter().enumerate() {
            if let Some(c) = self.member_right.get_mut(i) {
                *c += u64::from(right);
            }
            if let Some(c) = self.member_right_when_ensemble_wrong.get_mut(i) {
                *c += u64::from(right && !ensemble_right);
            }
        }
    }

    /// Adds another fold's counts.
    pub fn merge(&mut self, other: &VoteAnalysis) {
        self.questions += other.questions;
        self.ensemble_right += other.ensemble_right;
        self.oracle_right += other.oracle_right;
        for (a, b) in self.member_right.iter_mut().zip(&other.member_right) {
            *a += b;
        }
        let pairs = self
            .member_right_when_ensemble_wrong
            .iter_mut()
            .zip(&other.member_right_when_ensemble_wrong);
        for (a, b) in pairs {
            *a += b;
        }
    }

    /// The analysis as a table: one row per member, then the ensemble and the oracle
    /// (instance accuracies; "right when the ensemble was wrong" as a share of its mistakes).
    pub fn table(&self, member_names: &[String]) -> String {
        let q = self.questions.max(1) as f64;
        let wrong = (self.questions - self.ensemble_right).max(1) as f64;
        let mut rows: Vec<Vec<String>> = member_names
            .iter()
            .enumerate()
            .map(|(i, name)| {
                let right = self.member_right.get(i).copied().unwrap_or(0);
                let rescue = self
                    .member_right_when_ensemble_wrong
                    .get(i)
                    .copied()
                    .unwrap_or(0);
                vec![
                    name.clone(),
                    format!("{:.4}", right as f64 / q),
                    format!("{rescue} ({:.1} %)", 100.0 * rescue as f64 / wrong),
                ]
            })
            .collect();
        rows.push(vec![
            "ensemble".into(),
            format!("{:.4}", self.ensemble_right as f64 / q),
            "-".into(),
        ]);
        rows.push(vec![
            "oracle (any member right)".into(),
            format!("{:.4}", self.oracle_right as f64 / q),
            "-".into(),
        ]);
        super::report::table(
            &["member", "accuracy", "right when the ensemble was wrong"],
            &rows,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_by_hand() {
        let mut a = VoteAnalysis::new(3);
        a.add(true, &[true, true, false]);
        a.add(false, &[false, true, false]);
        a.add(false, &[false, false, false]);
        let mut b = VoteAnalysis::new(3);
        b.add(false, &[true, false, true]);
        a.merge(&b);
        assert_eq!(
            a,
            VoteAnalysis {
                questions: 4,
                ensemble_right: 1,
                oracle_right: 3,
                member_right: vec![2, 2, 1],
                member_right_when_ensemble_wrong: vec![1, 1, 1],
            }
        );
        let t = a.table(&["esf".into(), "good".into(), "deep".into()]);
        assert!(t.contains("0.7500"), "oracle 3/4:\n{t}");
        assert!(t.contains("1 (33.3 %)"), "1 of 3 mistakes:\n{t}");
    }
}
