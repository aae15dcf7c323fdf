//! Unknown objects on real views of the shared (simulated) restaurant set: with calibrated
//! thresholds a category never taught is *unknown*, a taught one is still recognised, and in
//! self-supervised mode at the paper's k = 3 an unknown view founds a new category that later
//! views of the same object are recognised as. With three views per category only the
//! `midpoint` rule says unknown often (`auto` bounds the false unknowns and catches few
//! unseen views from so small a memory, `REPRODUCTION.md` "Open set"); `auto` is checked on
//! a memory of twenty views per category.

use lense::{
    agent::{self, ViewAgent},
    dataset::{Dataset, Layout},
    io::PointCloud,
    representation::{Context, MemberDefaults, MemberSpec, split_outside_parentheses},
};
use lense_core::{AgentConfig, Storage, UnknownThreshold};
use lense_tests::shared_dir;

/// Views `range` of `category`.
fn views(dataset: &Dataset, category: &str, range: std::ops::Range<usize>) -> Vec<PointCloud> {
    dataset
        .views()
        .iter()
        .filter(|v| v.category == category)
        .skip(range.start)
        .take(range.len())
        .map(|v| dataset.load(v).unwrap())
        .collect()
}

/// The handcrafted members the CLI's `teach` creates by default, k = 3, thresholds `unknown`.
fn new_agent(config: AgentConfig, unknown: UnknownThreshold) -> ViewAgent {
    let defaults = MemberDefaults {
        unknown,
        ..MemberDefaults::PAPER
    };
    let members: Vec<MemberSpec> = split_outside_parentheses("good+esf+vfh", '+')
        .into_iter()
        .flat_map(|m| MemberSpec::parse_grid(m, &defaults).unwrap())
        .collect();
    assert!(members.iter().all(|m| m.k == 3));
    agent::new_agent(&members, config, &Context::default()).unwrap()
}

fn teach(agent: &mut ViewAgent, dataset: &Dataset, category: &str, count: usize) {
    let taught = views(dataset, category, 0..count);
    let refs: Vec<&[_]> = taught.iter().map(|c| c.points.as_slice()).collect();
    agent.teach(category, &refs).unwrap();
}

const KNOWN: [&str; 4] = ["bowl", "fork", "cocacola", "plate"];

/// Teaches `KNOWN` with `count` views each, then asks views `asked` of them and of four
/// untaught categories: (known views right, unseen views unknown), of 12 each.
fn ask_known_and_unseen(
    unknown: UnknownThreshold,
    count: usize,
    asked: std::ops::Range<usize>,
) -> (usize, usize) {
    let dataset = Dataset::open(&shared_dir().join("datasets/restaurant"), Layout::Auto).unwrap();
    let mut agent = new_agent(AgentConfig::default(), unknown);
    for c in KNOWN {
        teach(&mut agent, &dataset, c, count);
    }
    for m in &agent.members().0 {
        let t = m.calibration.threshold(m.params.distance);
        let mid = m.calibration.midpoint(m.params.distance);
        assert!(
            t.is_some() && mid.is_some(),
            "{} calibrated both thresholds",
            m.representation.name()
        );
    }
    let mut known_right = 0;
    for c in KNOWN {
        for v in views(&dataset, c, asked.clone()) {
            let r = agent.ask(&v.points).unwrap();
            known_right += usize::from(r.verdict.label == agent.labels().find(c));
        }
    }
    let mut unseen = 0;
    for c in ["knife", "milk", "mug", "yogurt"] {
        for v in views(&dataset, c, asked.clone()) {
            let r = agent.ask(&v.points).unwrap();
            assert!(
                r.verdict.novelty.is_some(),
                "calibrated thresholds give a novelty"
            );
            unseen += usize::from(r.verdict.label.is_none());
        }
    }
    eprintln!(
        "{unknown:?}, {count} views taught: known views right: {known_right} of 12; unseen views \
         unknown: {unseen} of 12"
    );
    (known_right, unseen)
}

#[test]
#[ignore = "needs ../shared"]
fn an_untaught_category_is_unknown_and_a_taught_one_is_not() {
    // Three views per category, the midpoint rule. Measured when written with the median
    // ensemble: 12 of 12 known views right, 7 of 12 unseen views unknown (the misses are
    // knives, which look like the taught forks, and mugs, like the cans); with the geometric
    // mean of the novelties, 11 and 6.
    let (known_right, unseen) = ask_known_and_unseen(UnknownThreshold::Midpoint, 3, 10..13);
    assert!(known_right >= 11, "known views right: {known_right} of 12");
    assert!(unseen >= 6, "unseen views answered unknown: {unseen} of 12");
}

#[test]
#[ignore = "needs ../shared"]
fn auto_keeps_known_views_and_catches_unseen_ones_from_twenty_views_a_category() {
    // Measured when written: 12 of 12 known views right, 9 of 12 unseen views unknown.
    let (known_right, unseen) = ask_known_and_unseen(UnknownThreshold::Auto, 20, 40..43);
    assert!(known_right >= 11, "known views right: {known_right} of 12");
    assert!(unseen >= 7, "unseen views answered unknown: {unseen} of 12");
}

#[test]
#[ignore = "needs ../shared"]
fn self_supervised_at_k3_recognises_a_category_founded_from_one_view() {
    let dataset = Dataset::open(&shared_dir().join("datasets/restaurant"), Layout::Auto).unwrap();
    // Three views per category: the midpoint rule, which says unknown from so small a memory.
    let mut agent = new_agent(
        AgentConfig {
            self_supervised: true,
            ..AgentConfig::default()
        },
        UnknownThreshold::Midpoint,
    );
    for c in KNOWN {
        teach(&mut agent, &dataset, c, 3);
    }
    let milk = views(&dataset, "milk", 0..1).remove(0);
    let first = agent.ask(&milk.points).unwrap();
    let founded = first
        .new_category
        .expect("a milk carton is unknown to a memory of bowls, forks, cans and plates");
    assert_eq!(agent.labels().name(founded), Some("category 5"));
    assert_eq!(agent.members().0[0].memory.count(founded), 1);
    // The same carton seen again (the view, and the view with every other point dropped, as
    // a coarser sensor would give): recognised as the founded category from its single stored
    // view. With a plain majority at k = 3 it would lose to its next two neighbours whenever
    // they share a category; only as many neighbours as the nearest category has instances
    // are counted.
    let coarser: Vec<_> = milk.points.iter().step_by(2).copied().collect();
    for (what, points) in [
        ("the same view", &milk.points),
        ("every other point", &coarser),
    ] {
        let r = agent.ask(points).unwrap();
        assert_eq!(r.verdict.label, Some(founded), "{what}");
        assert_eq!(r.new_category, None, "{what}: founds nothing new");
        let older_pair = r.answers.iter().any(|a| {
            let n = &a.neighbours;
            n.len() == 3 && n[0].label == founded && n[1].label == n[2].label
        });
        assert!(
            older_pair,
            "{what}: a member's next two neighbours share an older category (the case a plain \
             majority gets wrong)"
        );
    }
    // A taught category is still itself.
    let bowl = views(&dataset, "bowl", 20..21);
    let r = agent.ask(&bowl[0].points).unwrap();
    assert_eq!(r.verdict.label, agent.labels().find("bowl"));
}
