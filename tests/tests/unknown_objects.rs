//! Unknown objects on real views of the shared (simulated) restaurant set: with calibrated
//! thresholds (`auto`) a category never taught is *unknown*, a taught one is still
//! recognised, and in self-supervised mode at the paper's k = 3 an unknown view founds a new
//! category that later views of the same object are recognised as.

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

/// The handcrafted members the CLI's `teach` creates by default, thresholds `auto`, k = 3.
fn new_agent(config: AgentConfig) -> ViewAgent {
    let defaults = MemberDefaults {
        unknown: UnknownThreshold::Auto,
        ..MemberDefaults::PAPER
    };
    let members: Vec<MemberSpec> = split_outside_parentheses("good+esf+vfh", '+')
        .into_iter()
        .flat_map(|m| MemberSpec::parse_grid(m, &defaults).unwrap())
        .collect();
    assert!(members.iter().all(|m| m.k == 3));
    agent::new_agent(&members, config, &Context::default()).unwrap()
}

fn teach(agent: &mut ViewAgent, dataset: &Dataset, category: &str) {
    let taught = views(dataset, category, 0..3);
    let refs: Vec<&[_]> = taught.iter().map(|c| c.points.as_slice()).collect();
    agent.teach(category, &refs).unwrap();
}

const KNOWN: [&str; 4] = ["bowl", "fork", "cocacola", "plate"];

#[test]
#[ignore = "needs ../shared"]
fn an_untaught_category_is_unknown_and_a_taught_one_is_not() {
    let dataset = Dataset::open(&shared_dir().join("datasets/restaurant"), Layout::Auto).unwrap();
    let mut agent = new_agent(AgentConfig::default());
    for c in KNOWN {
        teach(&mut agent, &dataset, c);
    }
    for m in &agent.members().0 {
        let t = m.calibration.threshold(m.params.distance);
        assert!(
            t.is_some(),
            "{} calibrated a threshold",
            m.representation.name()
        );
    }
    let mut known_right = 0;
    for c in KNOWN {
        for v in views(&dataset, c, 10..13) {
            let r = agent.ask(&v.points).unwrap();
            known_right += usize::from(r.verdict.label == agent.labels().find(c));
        }
    }
    let mut unknown = 0;
    for c in ["knife", "milk", "mug", "yogurt"] {
        for v in views(&dataset, c, 10..13) {
            let r = agent.ask(&v.points).unwrap();
            assert!(
                r.verdict.novelty.is_some(),
                "calibrated thresholds give a novelty"
            );
            unknown += usize::from(r.verdict.label.is_none());
        }
    }
    eprintln!("known views right: {known_right} of 12; unseen views unknown: {unknown} of 12");
    // Measured when written: 12 of 12 known views right, 7 of 12 unseen views unknown (the
    // misses are knives, which look like the taught forks, and mugs, like the cans).
    assert!(known_right >= 11, "known views right: {known_right} of 12");
    assert!(
        unknown >= 6,
        "unseen views answered unknown: {unknown} of 12"
    );
}

#[test]
#[ignore = "needs ../shared"]
fn self_supervised_at_k3_recognises_a_category_founded_from_one_view() {
    let dataset = Dataset::open(&shared_dir().join("datasets/restaurant"), Layout::Auto).unwrap();
    let mut agent = new_agent(AgentConfig {
        self_supervised: true,
        ..AgentConfig::default()
    });
    for c in KNOWN {
        teach(&mut agent, &dataset, c);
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
