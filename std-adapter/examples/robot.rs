//! A robot's everyday loop with lense (paper §3.2: teach, ask, correct; no retraining):
//! load the agent's memory file (or start one), recognise each object it sees, and when the
//! user says an answer was wrong, store the view under the true category and save.
//!
//! The objects here are the built-in synthetic household views (no data needed); a real
//! robot would pass its segmented point clouds (`lense::io::read_cloud` for PCD/PLY files).
//!
//! `cargo run -p lense --example robot [-- MEMORY_FILE]` (default: a file in a temporary
//! folder, removed afterwards).

use anyhow::{Context as _, Result, bail};
use lense::{
    agent,
    representation::{Context, MemberSpec},
    synth::{self, SynthConfig},
};
use lense_core::AgentConfig;
use std::path::PathBuf;

fn main() -> Result<()> {
    let scratch = tempfile::tempdir()?;
    let memory: PathBuf = std::env::args_os()
        .nth(1)
        .map_or_else(|| scratch.path().join("robot.lense"), PathBuf::from);

    // What the camera sees: six categories, one object each, six views along its path.
    let views = synth::generate(&SynthConfig {
        categories: Some(6),
        instances: 1,
        views: 6,
        seed: 7,
        ..SynthConfig::default()
    })?;

    // First start: teach each category from its first view, and save the memory.
    let context = Context::default();
    if !memory.exists() {
        let members: Vec<MemberSpec> = ["good", "esf"]
            .iter()
            .map(|m| m.parse())
            .collect::<Result<_, _>>()?;
        let mut robot = agent::new_agent(&members, AgentConfig::default(), &context)?;
        let mut categories: Vec<&str> = Vec::new();
        for v in &views {
            if !categories.contains(&v.category.as_str()) {
                categories.push(&v.category);
            }
        }
        for name in categories {
            let lesson: Vec<&[_]> = views
                .iter()
                .filter(|v| v.category == name && v.view == 0)
                .map(|v| v.cloud.points.as_slice())
                .collect();
            robot.teach(name, &lesson)?;
            println!("taught `{name}` from {} views", lesson.len());
        }
        agent::save(&memory, &robot)?;
    }

    // Every later start: load what the robot knows, recognise, learn from corrections.
    let mut robot = agent::load(&memory, &context)?;
    let (mut right, mut corrected) = (0, 0);
    for view in views.iter().filter(|v| v.view > 0) {
        let answer = robot.ask(&view.cloud.points)?;
        let said = answer
            .verdict
            .label
            .and_then(|id| robot.labels().name(id))
            .unwrap_or("unknown")
            .to_owned();
        if said == view.category {
            right += 1;
            println!("{} view {}: {said}", view.instance, view.view);
        } else {
            // The user corrects the robot: the view is stored under its true category.
            robot.correct(&view.cloud.points, &view.category)?;
            corrected += 1;
            println!(
                "{} view {}: said {said}, corrected to {}",
                view.instance, view.view, view.category
            );
        }
    }
    agent::save(&memory, &robot).with_context(|| format!("saving {}", memory.display()))?;
    println!(
        "{right} recognised, {corrected} corrected; memory {}",
        memory.display()
    );
    if right == 0 {
        bail!("no view recognised: the agent learnt nothing");
    }
    Ok(())
}
