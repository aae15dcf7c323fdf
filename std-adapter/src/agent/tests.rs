use super::*;
use lense_core::{
    learning::agent::Members, learning::distance::Distance, learning::knn::KnnParams,
};

fn cylinder(radius: f32, height: f32) -> Vec<Point> {
    let mut pts = Vec::new();
    for i in 0..40 {
        for j in 0..20 {
            let a = i as f32 * std::f32::consts::PI / 40.0; // the visible half
            let z = j as f32 * height / 20.0;
            pts.push(Point::xyz(radius * a.cos(), radius * a.sin(), 0.8 + z));
        }
    }
    pts
}

fn members(text: &str) -> Vec<MemberSpec> {
    crate::representation::split_outside_parentheses(text, '+')
        .into_iter()
        .map(|m| m.parse().unwrap())
        .collect()
}

fn taught(text: &str) -> ViewAgent {
    let mut agent = new_agent(&members(text), AgentConfig::default(), &Context::default()).unwrap();
    let cans = [
        cylinder(0.03, 0.12),
        cylinder(0.032, 0.11),
        cylinder(0.031, 0.125),
    ];
    let plates = [
        cylinder(0.12, 0.01),
        cylinder(0.11, 0.012),
        cylinder(0.13, 0.011),
    ];
    agent.teach("can", &[&cans[0], &cans[1], &cans[2]]).unwrap();
    agent
        .teach("plate", &[&plates[0], &plates[1], &plates[2]])
        .unwrap();
    agent
}

#[test]
fn save_load_round_trip_keeps_answers_and_specifications() {
    let mut agent = taught("good(bins=5)+esf:chi2:1+vfh(radius=0.02)");
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("agent.lense");
    save(&path, &agent).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    let state = SavedState::parse(&bytes).unwrap();
    let saved: Vec<&str> = state.members().map(|m| m.header.name).collect();
    assert_eq!(
        saved,
        ["good(bins=5)", "esf(seed=1704067200)", "vfh(radius=0.02)"],
        "every parameter is recorded"
    );
    let mut back = load(&path, &Context::default()).unwrap();
    for q in [cylinder(0.03, 0.115), cylinder(0.125, 0.01)] {
        assert_eq!(
            agent.ask(&q).unwrap().verdict,
            back.ask(&q).unwrap().verdict
        );
    }
    assert_eq!(back.labels().find("plate"), agent.labels().find("plate"));
    let esf = back.members().get(1).unwrap();
    assert_eq!(
        (esf.params.distance, esf.params.k),
        (Distance::ChiSquared, 1)
    );
    assert_eq!(back.members().0[0].representation.dim(), 75);
}

#[test]
fn a_memory_with_bare_names_loads_with_the_old_defaults_and_is_upgraded() {
    // Members named as before parameters were recorded.
    let mut agent = taught("good+esf");
    for (learner, bare) in agent.members_mut().0.iter_mut().zip(["good", "esf"]) {
        learner.representation.set_name(bare.into());
    }
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("old.lense");
    save(&path, &agent).unwrap();
    let mut back = load(&path, &Context::default()).unwrap();
    let q = cylinder(0.03, 0.115);
    assert_eq!(
        agent.ask(&q).unwrap().verdict,
        back.ask(&q).unwrap().verdict
    );
    save(&path, &back).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    let names: Vec<String> = SavedState::parse(&bytes)
        .unwrap()
        .members()
        .map(|m| m.header.name.to_owned())
        .collect();
    assert_eq!(names, ["good(bins=9)", "esf(seed=1704067200)"]);
}

#[test]
fn a_member_that_cannot_be_rebuilt_is_refused_by_name() {
    let mut agent = taught("good");
    agent.members_mut().0[0]
        .representation
        .set_name("sift(bins=3)".into());
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("odd.lense");
    save(&path, &agent).unwrap();
    let err = load(&path, &Context::default()).err().unwrap().to_string();
    assert!(
        err.contains("odd.lense")
            && err.contains("member 0 `sift(bins=3)`")
            && err.contains("good, esf"),
        "{err}"
    );
}

#[test]
fn corrupt_file_is_refused_and_left_alone() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("agent.lense");
    let knn = KnnParams::default();
    let agent = new_agent(
        &[MemberSpec {
            representation: "good".into(),
            distance: knn.distance,
            k: knn.k,
            unknown: knn.unknown,
            quantization: lense_core::Quantization::Off,
        }],
        AgentConfig::default(),
        &Context::default(),
    )
    .unwrap();
    save(&path, &agent).unwrap();
    let mut bytes = std::fs::read(&path).unwrap();
    let last = bytes.len() - 1;
    bytes[last] ^= 0xFF;
    std::fs::write(&path, &bytes).unwrap();
    let err = load(&path, &Context::default()).err().unwrap().to_string();
    assert!(
        err.contains("agent.lense") && err.contains("checksum"),
        "{err}"
    );
    assert_eq!(
        std::fs::read(&path).unwrap(),
        bytes,
        "a refused file is not rewritten"
    );
}

#[test]
fn member_labels_are_short_and_unique() {
    let labels = member_labels([
        "good(bins=9)",
        "deep(model=a.toml,resolution=100,pooling=avg,order=occupancy,sha256=ab)",
        "deep(model=b.toml,resolution=100,pooling=concat,order=occupancy,sha256=cd)",
        "deep(model=c.toml,sha256=ef)",
        "esf",
    ]);
    assert_eq!(
        labels,
        ["good", "deep", "deep(pooling=concat)", "deep#2", "esf"]
    );
}
