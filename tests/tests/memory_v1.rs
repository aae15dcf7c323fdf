//! A memory file written before members recorded their specifications still works:
//! `fixtures/memory_v1.lense` was written by `lense teach` of commit d4660f5 (members named
//! `good`, `esf`, `vfh`, `grsd`) from views 0–2 of `cup`, `bowl` and `fork` of the restaurant
//! set (SIMULATED data), and `fixtures/memory_v1_recognize.txt` is what that release's
//! `lense recognize` printed for views 30 of the same categories. The bare names load with
//! that release's defaults, answer the same, and become full specifications when saved.

use lense::agent::{self, ViewAgent};
use lense::dataset::{Dataset, Layout, ViewSource};
use lense::representation::Context;
use lense_core::learning::memory::Storage;
use lense_core::learning::persist::SavedState;
use lense_tests::shared_dir;
use std::path::PathBuf;

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("fixtures")
        .join(name)
}

fn saved_names(bytes: &[u8]) -> Vec<String> {
    SavedState::parse(bytes)
        .unwrap()
        .members()
        .map(|m| m.header.name.to_owned())
        .collect()
}

const FULL: [&str; 4] = [
    "good(bins=9)",
    "esf(seed=1704067200)",
    "vfh(radius=0.03)",
    "grsd(radius=0.03,grsd_radius=0.05)",
];

#[test]
fn loads_with_the_first_release_defaults_and_is_upgraded_when_saved() {
    let bytes = std::fs::read(fixture("memory_v1.lense")).unwrap();
    assert_eq!(saved_names(&bytes), ["good", "esf", "vfh", "grsd"]);
    let agent = agent::load(&fixture("memory_v1.lense"), &Context::default()).unwrap();
    let names: Vec<&str> = agent
        .members()
        .0
        .iter()
        .map(|l| l.representation.name())
        .collect();
    assert_eq!(names, FULL);
    for category in ["cup", "bowl", "fork"] {
        assert!(agent.labels().find(category).is_some(), "{category}");
    }
    assert!(agent.members().0.iter().all(|l| l.memory.len() == 9));
    let dir = tempfile::tempdir().unwrap();
    let upgraded = dir.path().join("v2.lense");
    agent::save(&upgraded, &agent).unwrap();
    assert_eq!(saved_names(&std::fs::read(&upgraded).unwrap()), FULL);
    agent::load(&upgraded, &Context::default()).unwrap();
}

/// Each view's line as `lense recognize` prints it.
fn recognise(agent: &mut ViewAgent, name: &str, points: &[lense_core::Point]) -> String {
    let labels = agent::member_labels(agent.members().0.iter().map(|l| l.representation.name()));
    let r = agent.ask(points).unwrap();
    let label = |id: Option<lense_core::learning::labels::CategoryId>| {
        id.and_then(|id| agent.labels().name(id))
            .unwrap_or("unknown")
            .to_owned()
    };
    let members: Vec<String> = r
        .answers
        .iter()
        .zip(&labels)
        .map(|(a, m)| {
            format!(
                "{m}={} ({} votes, d={:.4})",
                label(a.label),
                a.votes,
                a.distance
            )
        })
        .collect();
    format!(
        "{name}: {} (votes {}, distance {:.4}) [{}]",
        label(r.verdict.label),
        r.verdict.votes,
        r.verdict.distance,
        members.join(", ")
    )
}

#[test]
#[ignore = "needs ../shared (the restaurant set)"]
fn answers_as_the_release_that_wrote_it() {
    let dataset = Dataset::open(&shared_dir().join("datasets/restaurant"), Layout::Auto).unwrap();
    let expected = std::fs::read_to_string(fixture("memory_v1_recognize.txt")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let upgraded = dir.path().join("v2.lense");
    let old = agent::load(&fixture("memory_v1.lense"), &Context::default()).unwrap();
    agent::save(&upgraded, &old).unwrap();
    let mut lines = 0;
    for file in [fixture("memory_v1.lense"), upgraded] {
        let mut agent = agent::load(&file, &Context::default()).unwrap();
        for line in expected.lines() {
            let name = line.split(": ").next().unwrap();
            let view = dataset
                .views()
                .iter()
                .find(|v| matches!(&v.source, ViewSource::Archive { member, .. } if member == name))
                .unwrap_or_else(|| panic!("{name} not in the restaurant set"));
            let points = dataset.load(view).unwrap().points;
            // The same answers and distances to the last digit. Only VFH's member label
            // differs: that release's VFH radius (0.03 m) is no longer the default (0.006 m),
            // so its member is now named with it.
            let expected = line.replace(", vfh=", ", vfh(radius=0.03)=");
            assert_eq!(
                recognise(&mut agent, name, &points),
                expected,
                "{}",
                file.display()
            );
            lines += 1;
        }
    }
    assert_eq!(lines, 6);
}
