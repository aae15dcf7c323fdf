//! Open-set evaluation: how well a method says *unknown* to categories it was never taught
//! (paper §3.2's dissimilarity threshold, calibrated as in `lense_core::learning::unknown`).
//!
//! One run: the categories are shuffled; the first `known` are taught with `teach_views`
//! views each (the open-ended protocol's three by default, spec `protocol.md` §1.2); then every
//! remaining view of a taught category is asked (a *known* question) and every view of a
//! held-back category (an *unknown* question). Nothing is corrected, so every question sees
//! the same memory. Pooled over runs:
//! - **known accuracy**: known questions answered with their true category (an *unknown*
//!   answer is wrong);
//! - **unknown recall / precision**: of the unknown questions, the share answered unknown; of
//!   the unknown answers, the share that were unknown questions;
//! - **AUROC** of the ensemble's novelty ([`lense_core::Verdict::novelty`]) as a score for
//!   "unknown question" (ties count one half; 0.5 when no member has a threshold);
//! - the **threshold sweep**: every member's threshold scaled together (an answer is unknown
//!   when the novelty exceeds s instead of 1), known accuracy against unknown recall;
//! - **by held-back category**: the share of each category's views answered unknown, pooled
//!   over the runs that held it back, and how many categories had most of their views
//!   answered unknown (share above one half; issue 11's "most held-back categories").

use super::{
    EvalError, FeatureSet, FeatureView, build_agent,
    method::Method,
    metrics::ratio,
    open_ended::Order,
    plot::{self, LineChart, PlotFormat, Series},
    report::{self, Provenance},
    runs_plan::{RunsConfig, RunsPlan},
};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Settings of the open-set evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct OpenSetConfig {
    /// Categories taught; the others are held back.
    pub known: usize,
    /// Views taught per known category.
    pub teach_views: usize,
    /// Independent runs, each with its own category and view order.
    pub runs: usize,
    /// Seed of the orders.
    pub seed: u64,
}

impl Default for OpenSetConfig {
    fn default() -> Self {
        OpenSetConfig {
            known: 10,
            teach_views: 3,
            runs: 10,
            seed: 0,
        }
    }
}

/// What one question gave.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Question {
    /// True for a view of a taught category.
    pub known: bool,
    /// True when the fused category (before the unknown decision) is the true one.
    pub candidate_right: bool,
    /// The ensemble's novelty (`None` without thresholds).
    pub novelty: Option<f32>,
    /// True when the answer was *unknown*.
    pub said_unknown: bool,
    /// The view's category, an index into the set's categories; `None` in outcomes written
    /// by a lense that did not record it.
    #[serde(default)]
    pub category: Option<usize>,
}

/// How one held-back category's views were answered.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CategoryUnknown {
    /// The category's name.
    pub category: String,
    /// Its views asked as unknown questions, over every run that held it back.
    pub questions: usize,
    /// The share of them answered unknown.
    pub answered_unknown: f64,
}

/// One point of the threshold sweep.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SweepPoint {
    /// The novelty above which an answer is unknown (1 = the thresholds as calibrated).
    pub scale: f64,
    /// Known accuracy at that scale.
    pub known_accuracy: f64,
    /// Unknown recall at that scale.
    pub unknown_recall: f64,
}

/// One method's open-set figures, pooled over the runs.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OpenSetResult {
    /// The method's canonical name.
    pub method: String,
    /// Known questions asked.
    pub known_questions: usize,
    /// Unknown questions asked.
    pub unknown_questions: usize,
    /// Known questions answered with their true category.
    pub known_accuracy: f64,
    /// The same, for the method with its thresholds off (the fused category always).
    pub known_accuracy_without_unknown: f64,
    /// Unknown questions answered unknown.
    pub unknown_recall: f64,
    /// Unknown answers that were unknown questions.
    pub unknown_precision: f64,
    /// Area under the ROC curve of the novelty as an unknown score.
    pub auroc: f64,
    /// Known accuracy against unknown recall as the thresholds are scaled.
    pub sweep: Vec<SweepPoint>,
    /// Each category ever held back, in the set's order, with the share of its views
    /// answered unknown; `None` (`null`) when some unknown question's category was not
    /// recorded (outcomes written before categories were), rather than a wrong attribution.
    pub unknown_by_category: Option<Vec<CategoryUnknown>>,
    /// Of those, the categories with more than half of their views answered unknown (`None`
    /// with `unknown_by_category`).
    pub categories_mostly_unknown: Option<usize>,
}

/// The figures of pooled `questions` (module documentation); `categories` names the set's
/// categories (a category index beyond it is named by its number).
pub fn summarise(method: &str, categories: &[String], questions: &[Question]) -> OpenSetResult {
    let known: Vec<&Question> = questions.iter().filter(|q| q.known).collect();
    let unknown: Vec<&Question> = questions.iter().filter(|q| !q.known).collect();
    let count =
        |qs: &[&Question], f: &dyn Fn(&Question) -> bool| qs.iter().filter(|q| f(q)).count();
    let said_unknown = questions.iter().filter(|q| q.said_unknown).count();
    let caught = count(&unknown, &|q| q.said_unknown);
    let mut scales: Vec<f64> = questions
        .iter()
        .filter_map(|q| q.novelty)
        .map(f64::from)
        .filter(|n| n.is_finite())
        .collect();
    scales.sort_by(f64::total_cmp);
    scales.dedup();
    // At most 101 points: the novelty quantiles, and 1 (the calibrated thresholds).
    let step = (scales.len() / 100).max(1);
    let mut points: Vec<f64> = scales.iter().step_by(step).copied().collect();
    if let Some(&last) = scales.last() {
        points.push(last);
    }
    points.push(1.0);
    points.sort_by(f64::total_cmp);
    points.dedup();
    let beyond = |q: &Question, s: f64| q.novelty.is_some_and(|n| f64::from(n) > s);
    let sweep = points
        .into_iter()
        .map(|s| SweepPoint {
            scale: s,
            known_accuracy: ratio(
                count(&known, &|q| q.candidate_right && !beyond(q, s)) as f64,
                known.len() as f64,
            ),
            unknown_recall: ratio(
                count(&unknown, &|q| beyond(q, s)) as f64,
                unknown.len() as f64,
            ),
        })
        .collect();
    let unknown_by_category = by_category(categories, &unknown);
    let categories_mostly_unknown = unknown_by_category
        .as_ref()
        .map(|by| by.iter().filter(|c| c.answered_unknown > 0.5).count());
    OpenSetResult {
        method: method.to_string(),
        known_questions: known.len(),
        unknown_questions: unknown.len(),
        known_accuracy: ratio(
            count(&known, &|q| q.candidate_right && !q.said_unknown) as f64,
            known.len() as f64,
        ),
        known_accuracy_without_unknown: ratio(
            count(&known, &|q| q.candidate_right) as f64,
            known.len() as f64,
        ),
        unknown_recall: ratio(caught as f64, unknown.len() as f64),
        unknown_precision: ratio(caught as f64, said_unknown as f64),
        auroc: auroc(&unknown, &known),
        sweep,
        unknown_by_category,
        categories_mostly_unknown,
    }
}

/// The share of each held-back category's `unknown` questions answered unknown, in the set's
/// order; `None` when a question's category is not recorded.
fn by_category(categories: &[String], unknown: &[&Question]) -> Option<Vec<CategoryUnknown>> {
    let mut held_back: std::collections::BTreeMap<usize, (usize, usize)> = Default::default();
    for q in unknown {
        let (asked, said) = held_back.entry(q.category?).or_default();
        *asked += 1;
        *said += usize::from(q.said_unknown);
    }
    let shares = held_back
        .into_iter()
        .map(|(c, (asked, said))| CategoryUnknown {
            category: categories.get(c).cloned().unwrap_or_else(|| c.to_string()),
            questions: asked,
            answered_unknown: ratio(said as f64, asked as f64),
        })
        .collect();
    Some(shares)
}

/// P(score of a positive > score of a negative) + ½ P(equal), over every pair (Mann–Whitney);
/// a missing novelty scores 0.
fn auroc(positives: &[&Question], negatives: &[&Question]) -> f64 {
    if positives.is_empty() || negatives.is_empty() {
        return 0.5;
    }
    let score = |q: &Question| q.novelty.map_or(0.0, f64::from);
    let mut neg: Vec<f64> = negatives.iter().map(|q| score(q)).collect();
    neg.sort_by(f64::total_cmp);
    let mut total = 0.0;
    for p in positives.iter().map(|q| score(q)) {
        let below = neg.partition_point(|&n| n < p);
        let equal = neg[below..].partition_point(|&n| n <= p);
        total += below as f64 + 0.5 * equal as f64;
    }
    total / (positives.len() as f64 * neg.len() as f64)
}

/// Runs one order: teaches the first `config.known` categories of `order`, then asks every
/// other view.
pub fn questions(
    set: &FeatureSet,
    method: &Method,
    order: &Order,
    config: &OpenSetConfig,
) -> Result<Vec<Question>, EvalError> {
    let categories = set.categories().len();
    if config.known == 0 || config.known >= categories {
        return Err(EvalError::Data(format!(
            "the open-set evaluation needs 1 ≤ --known < {categories} (the categories), got {}",
            config.known
        )));
    }
    let core = |cause| EvalError::Core {
        context: format!("open-set run of {method}"),
        cause,
    };
    let mut agent = build_agent(set, method)?;
    let view = |c: usize, v: usize| set.view((c, v));
    let order_of = |c: usize| order.views.get(c).map_or(&[][..], Vec::as_slice);
    let (known, held_back) = order.categories.split_at(config.known);
    let mut id_of = vec![None; categories];
    for &c in known {
        let taught: Vec<&FeatureView> = order_of(c)
            .iter()
            .take(config.teach_views)
            .filter_map(|&v| view(c, v))
            .collect();
        if taught.len() < config.teach_views {
            return Err(EvalError::Data(format!(
                "category `{}` has fewer than {} views to teach",
                set.categories()[c],
                config.teach_views
            )));
        }
        id_of[c] = Some(agent.teach(&set.categories()[c], &taught).map_err(core)?);
    }
    let asked = known
        .iter()
        .map(|&c| (c, true, config.teach_views))
        .chain(held_back.iter().map(|&c| (c, false, 0)));
    let mut out = Vec::new();
    for (c, is_known, skip) in asked {
        for &v in order_of(c).iter().skip(skip) {
            let Some(features) = view(c, v) else {
                continue;
            };
            let verdict = agent.ask(features).map_err(core)?.verdict;
            out.push(Question {
                known: is_known,
                candidate_right: is_known && verdict.candidate == id_of[c],
                novelty: verdict.novelty,
                said_unknown: verdict.label.is_none(),
                category: Some(c),
            });
        }
    }
    Ok(out)
}

/// `eval open-set` as units ([`super::runs_plan`]): each unit's outcome is the questions of
/// one run; a method's figures pool the questions of all its runs.
pub type OpenSetPlan = RunsPlan<OpenSetConfig>;

impl RunsConfig for OpenSetConfig {
    type Run = Vec<Question>;
    type Summary = OpenSetResult;

    fn runs(&self) -> usize {
        self.runs
    }

    fn seed(&self) -> u64 {
        self.seed
    }

    fn run(
        &self,
        set: &FeatureSet,
        method: &Method,
        order: &Order,
    ) -> Result<Vec<Question>, EvalError> {
        questions(set, method, order, self)
    }

    fn summarise(
        &self,
        method: &str,
        categories: &[String],
        runs: Vec<Vec<Question>>,
    ) -> OpenSetResult {
        summarise(method, categories, &runs.concat())
    }
}

/// The results as a table: one row per method.
pub fn table(results: &[OpenSetResult]) -> String {
    let f = |x: f64| format!("{x:.4}");
    let rows: Vec<Vec<String>> = results
        .iter()
        .map(|r| {
            vec![
                r.method.clone(),
                f(r.known_accuracy),
                f(r.known_accuracy_without_unknown),
                f(r.unknown_recall),
                f(r.unknown_precision),
                f(r.auroc),
                match (r.categories_mostly_unknown, &r.unknown_by_category) {
                    (Some(mostly), Some(by)) => format!("{mostly}/{}", by.len()),
                    _ => UNAVAILABLE.into(),
                },
                format!("{}/{}", r.known_questions, r.unknown_questions),
            ]
        })
        .collect();
    report::table(
        &[
            "method",
            "known acc",
            "known acc (unknown off)",
            "unknown recall",
            "unknown precision",
            "AUROC",
            "categories mostly unknown",
            "questions known/unknown",
        ],
        &rows,
    )
}

/// What the tables show for a method whose per-category shares are unknown.
const UNAVAILABLE: &str = "n/a";

/// The share of each held-back category's views answered unknown: one row per category, one
/// column per method (numbered in the order of [`table`]'s rows); a method without the shares
/// is marked unavailable and named below the table.
pub fn category_table(results: &[OpenSetResult]) -> String {
    let mut names: Vec<&str> = Vec::new();
    for r in results {
        for c in r.unknown_by_category.iter().flatten() {
            if !names.contains(&c.category.as_str()) {
                names.push(&c.category);
            }
        }
    }
    let rows: Vec<Vec<String>> = names
        .iter()
        .map(|&name| {
            let mut row = vec![name.to_string()];
            row.extend(results.iter().map(|r| {
                match &r.unknown_by_category {
                    None => UNAVAILABLE.into(),
                    Some(by) => by
                        .iter()
                        .find(|c| c.category == name)
                        .map_or_else(|| "-".into(), |c| format!("{:.2}", c.answered_unknown)),
                }
            }));
            row
        })
        .collect();
    let heads: Vec<String> = std::iter::once("held-back category, answered unknown".to_string())
        .chain((1..=results.len()).map(|i| format!("method {i}")))
        .collect();
    let heads: Vec<&str> = heads.iter().map(String::as_str).collect();
    let mut out = report::table(&heads, &rows);
    for (i, r) in results.iter().enumerate() {
        if r.unknown_by_category.is_none() {
            out.push_str(&format!(
                "method {} ({}): per-category shares unavailable, its shards were written \
                 before lense recorded the questions' categories\n",
                i + 1,
                r.method
            ));
        }
    }
    out
}

/// Writes `results.json` (settings and every figure, the sweeps included) and
/// `open_set.png` (known accuracy against unknown recall along each method's sweep) into
/// `dir`.
pub fn write(
    dir: &Path,
    categories: &[String],
    results: &[OpenSetResult],
    config: &OpenSetConfig,
    plots: PlotFormat,
    provenance: &Provenance,
) -> Result<(), EvalError> {
    std::fs::create_dir_all(dir).map_err(|e| EvalError::Output {
        path: dir.to_path_buf(),
        message: e.to_string(),
    })?;
    let mut json = report::head("open-set", provenance, categories);
    json.insert("config".into(), serde_json::json!(config));
    json.insert("methods".into(), serde_json::json!(results));
    report::write_json(&dir.join("results.json"), &serde_json::Value::Object(json))?;
    let series: Vec<Series> = results
        .iter()
        .map(|r| {
            let points = r
                .sweep
                .iter()
                .map(|p| (p.unknown_recall, p.known_accuracy))
                .collect();
            (r.method.clone(), points)
        })
        .collect();
    plot::line_chart(
        &dir.join("open_set"),
        plots,
        &LineChart {
            title: "open set: known accuracy against unknown recall as the thresholds move",
            x_label: "unknown recall",
            y_label: "known accuracy",
            series: &series,
            y_range: Some(0.0..1.0),
            ..LineChart::default()
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eval::FeatureView;

    fn set() -> FeatureSet {
        // One 1-d feature "x" (values exact in binary). A: 0, 0.25, 0.5, 0.75;
        // B: 8, 8.25, 8.5, 8.75; C: 1, 32, 40.
        let views = |xs: &[f32]| {
            xs.iter()
                .map(|&x| FeatureView {
                    features: vec![vec![x]],
                })
                .collect::<Vec<_>>()
        };
        FeatureSet::new(
            vec!["x".into()],
            vec!["A".into(), "B".into(), "C".into()],
            vec![
                views(&[0.0, 0.25, 0.5, 0.75]),
                views(&[8.0, 8.25, 8.5, 8.75]),
                views(&[1.0, 32.0, 40.0]),
            ],
        )
        .unwrap()
    }

    /// Hand-worked: k = 1, Euclidean, fixed threshold 1. Taught A {0, 0.25} and B {8, 8.25};
    /// asked A 0.5, 0.75 (nearest A 0.25 at 0.25, 0.5: right), B 8.5, 8.75 (right), C 1
    /// (nearest A at 0.75: answered "A", not unknown), C 32 and 40 (nearest B 8.25 at 23.75
    /// and 31.75: unknown). Known accuracy 4/4, unknown recall 2/3, precision 2/2. Novelties
    /// (distance / 1): known 0.25, 0.5, 0.25, 0.5; unknown 0.75, 23.75, 31.75 → every unknown
    /// question scores above every known one: AUROC 1.
    #[test]
    fn a_small_run_matches_the_hand_worked_figures() {
        let set = set();
        let method: Method = "x:euclidean:1:1".parse().unwrap();
        let order = Order::identity(&set);
        let config = OpenSetConfig {
            known: 2,
            teach_views: 2,
            runs: 1,
            seed: 0,
        };
        let qs = questions(&set, &method, &order, &config).unwrap();
        let novelties: Vec<f32> = qs.iter().map(|q| q.novelty.unwrap()).collect();
        assert_eq!(novelties, [0.25, 0.5, 0.25, 0.5, 0.75, 23.75, 31.75]);
        let names = ["A".to_string(), "B".to_string(), "C".to_string()];
        let r = summarise("x", &names, &qs);
        assert_eq!((r.known_questions, r.unknown_questions), (4, 3));
        assert_eq!(r.known_accuracy, 1.0);
        assert!((r.unknown_recall - 2.0 / 3.0).abs() < 1e-12);
        assert_eq!(r.unknown_precision, 1.0);
        assert_eq!(r.auroc, 1.0);
        // Sweep: at s = 0.25 only the two known questions at 0.25 stay known (2/4) and every
        // unknown question is beyond it (3/3); at 0.5 all known stay (4/4), still 3/3; at 1,
        // the calibrated point, recall 2/3.
        let at = |s: f64| r.sweep.iter().find(|p| p.scale == s).unwrap();
        assert_eq!(
            (at(0.25).known_accuracy, at(0.25).unknown_recall),
            (0.5, 1.0)
        );
        assert_eq!((at(0.5).known_accuracy, at(0.5).unknown_recall), (1.0, 1.0));
        assert!((at(1.0).unknown_recall - 2.0 / 3.0).abs() < 1e-12);
        // By held-back category: only C was held back, 2 of its 3 views answered unknown →
        // 2/3 > ½, one category of one mostly unknown.
        assert_eq!(
            r.unknown_by_category,
            Some(vec![CategoryUnknown {
                category: "C".into(),
                questions: 3,
                answered_unknown: 2.0 / 3.0,
            }])
        );
        assert_eq!(r.categories_mostly_unknown, Some(1));
        let tables = category_table(&[r]);
        assert!(tables.contains("C") && tables.contains("0.67"), "{tables}");
    }

    #[test]
    fn categories_are_mostly_unknown_above_one_half() {
        // Held back: category 0 with 2 of 4 unknown (½: not most), category 2 with 2 of 3,
        // category 1 known only; a category without a name is named by its index.
        let q = |known: bool, category: usize, said_unknown: bool| Question {
            known,
            candidate_right: known,
            novelty: Some(if said_unknown { 2.0 } else { 0.5 }),
            said_unknown,
            category: Some(category),
        };
        let qs = [
            q(false, 0, true),
            q(false, 0, true),
            q(false, 0, false),
            q(false, 0, false),
            q(true, 1, false),
            q(false, 2, true),
            q(false, 2, false),
            q(false, 2, true),
        ];
        let r = summarise("m", &["zero".to_string()], &qs);
        let shares: Vec<(&str, usize, f64)> = r
            .unknown_by_category
            .iter()
            .flatten()
            .map(|c| (c.category.as_str(), c.questions, c.answered_unknown))
            .collect();
        assert_eq!(shares, [("zero", 4, 0.5), ("2", 3, 2.0 / 3.0)]);
        assert_eq!(r.categories_mostly_unknown, Some(1));
        assert!(table(&[r]).contains("1/2"));
    }

    /// Outcomes written before the questions' categories were recorded still merge, and no
    /// category is given their shares: the per-category figures are unavailable (`null`),
    /// also when only some runs lack the categories.
    #[test]
    fn questions_without_a_category_are_attributed_to_none() {
        let old = r#"[{"known":true,"candidate_right":true,"novelty":0.5,"said_unknown":false},
            {"known":false,"candidate_right":false,"novelty":1.5,"said_unknown":true}]"#;
        let new = r#"[{"known":true,"candidate_right":true,"novelty":0.5,"said_unknown":false,
            "category":1},
            {"known":false,"candidate_right":false,"novelty":1.5,"said_unknown":true,
            "category":0}]"#;
        let value = |text: &str| serde_json::from_str::<serde_json::Value>(text).unwrap();
        let plan = |runs: usize| OpenSetPlan {
            config: OpenSetConfig {
                known: 1,
                runs,
                ..OpenSetConfig::default()
            },
            categories: vec!["A".into(), "B".into()],
            methods: vec!["m".into()],
        };
        let aggregate = |plan: OpenSetPlan, outcomes: Vec<(usize, serde_json::Value)>| {
            let outcomes = crate::eval::shard::Outcomes::complete(plan.units(), outcomes);
            plan.aggregate(&outcomes.unwrap()).unwrap()
        };
        let old_only = aggregate(plan(1), vec![(0, value(old))]);
        let mixed = aggregate(plan(2), vec![(0, value(new)), (1, value(old))]);
        for results in [&old_only, &mixed] {
            let r = &results[0];
            assert_eq!(
                (r.unknown_by_category.clone(), r.categories_mostly_unknown),
                (None, None)
            );
            assert_eq!(r.unknown_recall, 1.0); // the other figures do not need the categories
            let json = serde_json::to_value(r).unwrap();
            assert!(json["unknown_by_category"].is_null(), "{json}");
            assert!(table(results).contains("n/a"), "{}", table(results));
            let by = category_table(results);
            assert!(
                !by.contains('A') && by.contains("method 1 (m): per-category shares unavailable"),
                "{by}"
            );
        }
        let recorded = aggregate(plan(1), vec![(0, value(new))]);
        assert_eq!(recorded[0].categories_mostly_unknown, Some(1));
    }

    #[test]
    fn auroc_counts_ties_as_one_half() {
        let q = |known: bool, n: f32| Question {
            known,
            candidate_right: known,
            novelty: Some(n),
            said_unknown: false,
            category: Some(0),
        };
        // Unknown 0.5, 2; known 0.5, 1 → pairs (0.5,0.5) ½, (0.5,1) 0, (2,0.5) 1, (2,1) 1 →
        // 2.5 / 4.
        let qs = [q(false, 0.5), q(false, 2.0), q(true, 0.5), q(true, 1.0)];
        assert!((summarise("m", &[], &qs).auroc - 0.625).abs() < 1e-12);
        // No novelty at all: 0.5.
        let none = [
            Question {
                novelty: None,
                ..q(false, 0.0)
            },
            Question {
                novelty: None,
                ..q(true, 0.0)
            },
        ];
        assert_eq!(summarise("m", &[], &none).auroc, 0.5);
    }

    #[test]
    fn known_must_leave_categories_held_back() {
        let set = set();
        let method: Method = "x:euclidean:1:1".parse().unwrap();
        let order = Order::identity(&set);
        for known in [0, 3] {
            let config = OpenSetConfig {
                known,
                teach_views: 2,
                runs: 1,
                seed: 0,
            };
            assert!(questions(&set, &method, &order, &config).is_err());
        }
    }
}
