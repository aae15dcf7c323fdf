//! # lense
//!
//! lense on a host: the `no_std` core ([`lense_core`]) plus Vec-backed conveniences,
//! point-cloud and dataset I/O, the registry of representations, CNN embeddings, the host
//! agent and its memory file, and the paper's evaluations. The `lense` binary is a thin
//! command line over this library.
//!
//! Teach two categories from a few views, recognise a new view, correct a mistake, and keep
//! the agent in a memory file between runs (paper §3.2):
//!
//! ```
//! use lense::{agent, representation::{Context, MemberSpec}};
//! use lense_core::{AgentConfig, Point};
//!
//! // Views as a robot's segmentation gives them (metres, sensor at the origin): the
//! // visible half of a cylinder of radius r and height h, 0.8 m away.
//! let half_cylinder = |r: f32, h: f32| -> Vec<Point> {
//!     (0..800)
//!         .map(|i| {
//!             let a = (i % 40) as f32 * std::f32::consts::PI / 40.0;
//!             let z = (i / 40) as f32 * h / 20.0;
//!             Point::xyz(r * a.cos(), h / 2.0 - z, 0.8 - r * a.sin())
//!         })
//!         .collect()
//! };
//! let members: Vec<MemberSpec> = ["good", "esf"]
//!     .iter()
//!     .map(|m| m.parse())
//!     .collect::<Result<_, _>>()?;
//! let context = Context::default();
//! let mut robot = agent::new_agent(&members, AgentConfig::default(), &context)?;
//! robot.teach("can", &[&half_cylinder(0.03, 0.12), &half_cylinder(0.034, 0.12)])?;
//! robot.teach("plate", &[&half_cylinder(0.12, 0.015), &half_cylinder(0.13, 0.015)])?;
//!
//! let answer = robot.ask(&half_cylinder(0.032, 0.12))?;
//! let name = answer.verdict.label.and_then(|id| robot.labels().name(id));
//! assert_eq!(name, Some("can"));
//! robot.correct(&half_cylinder(0.06, 0.05), "bowl")?; // a correction stores the view
//!
//! let file = std::env::temp_dir().join(format!("lense-doc-{}.lense", std::process::id()));
//! agent::save(&file, &robot)?;
//! let mut again = agent::load(&file, &context)?;
//! assert_eq!(again.ask(&half_cylinder(0.032, 0.12))?.verdict, answer.verdict);
//! assert_eq!(again.labels().len(), 3);
//! std::fs::remove_file(&file)?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod agent;
pub mod bounded_read;
pub mod dataset;
pub mod deep;
pub mod demo;
pub mod eval;
pub mod file_guard;
pub mod io;
pub mod label_check;
pub mod perturb;
pub mod representation;
pub mod scene;
#[cfg(feature = "serve")]
pub mod serve;
pub mod slurm;
pub mod surface;
pub mod synth;
pub mod view_limits;
