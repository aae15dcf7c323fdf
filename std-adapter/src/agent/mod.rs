//! The agent behind `lense teach / recognize / correct`: a host ensemble of handcrafted
//! learners over point-cloud views, kept in a memory file between runs.
//!
//! A memory file is the core's saved state ([`lense_core::persist`]); its members' names say
//! which representation each is (`good`, `esf`, `vfh`, `grsd`, with the defaults of
//! [`Descriptor`]), so loading rebuilds the same ensemble before reading the memories back.
//! Views are taken in the sensor frame with the sensor at the origin, as PCD files store them.

use crate::{
    memory::{HostAgent, HostLearner, HostMembers, VecMemory},
    memory_file::{self, MemoryFileError},
    representation::{Descriptor, HandcraftedRepresentation},
};
use lense_core::{
    Point, agent::AgentConfig, knn::KnnParams, learner::Learner, persist::SavedState,
};
use std::path::{Path, PathBuf};

/// The agent a memory file holds.
pub type ViewAgent = HostAgent<[Point]>;

/// Why an agent could not be made, loaded or saved.
#[derive(Debug, thiserror::Error)]
pub enum AgentFileError {
    /// Reading or writing the file failed, or it is not a valid memory.
    #[error(transparent)]
    File(#[from] MemoryFileError),
    /// The file is valid but names a representation this build cannot rebuild.
    #[error(
        "{path}: member `{name}` is not a representation lense can rebuild (good, esf, vfh, grsd)"
    )]
    UnknownMember {
        /// The file.
        path: PathBuf,
        /// The member's name.
        name: String,
    },
    /// The agent refused an operation (capacity, dimensions, names).
    #[error("{path}: {cause}")]
    Agent {
        /// The file.
        path: PathBuf,
        /// The cause.
        cause: lense_core::Error,
    },
}

/// A new agent with one learner per `(descriptor, k-NN settings)`.
pub fn new_agent(
    members: &[(Descriptor, KnnParams)],
    config: AgentConfig,
) -> Result<ViewAgent, lense_core::Error> {
    let mut list: Vec<Box<dyn lense_core::learner::Member<[Point]> + Send>> = Vec::new();
    for &(descriptor, params) in members {
        let representation = HandcraftedRepresentation {
            descriptor,
            viewpoint: [0.0; 3],
        };
        let dim = descriptor.dim();
        let learner: HostLearner<HandcraftedRepresentation> =
            Learner::new(representation, VecMemory::new(dim), params, vec![0.0; dim])?;
        list.push(Box::new(learner));
    }
    HostAgent::new(HostMembers(list), config)
}

/// Loads the agent saved in `path`, rebuilding its members from their names.
pub fn load(path: &Path) -> Result<ViewAgent, AgentFileError> {
    let bytes = memory_file::read_verified(path)?;
    let invalid = |cause| MemoryFileError::Invalid {
        path: path.to_owned(),
        cause,
    };
    let state = SavedState::parse(&bytes).map_err(invalid)?;
    let mut members = Vec::new();
    for m in state.members() {
        let descriptor =
            Descriptor::from_name(m.header.name).ok_or_else(|| AgentFileError::UnknownMember {
                path: path.to_owned(),
                name: m.header.name.to_owned(),
            })?;
        members.push((descriptor, m.header.knn));
    }
    let agent_error = |cause| AgentFileError::Agent {
        path: path.to_owned(),
        cause,
    };
    let mut agent = new_agent(&members, state.config).map_err(agent_error)?;
    agent.load(&bytes).map_err(invalid)?;
    Ok(agent)
}

/// Saves `agent` into `path` atomically.
pub fn save(path: &Path, agent: &ViewAgent) -> Result<(), AgentFileError> {
    let agent_error = |cause| AgentFileError::Agent {
        path: path.to_owned(),
        cause,
    };
    let mut buf = vec![0u8; agent.saved_len().map_err(agent_error)?];
    let n = agent.save(&mut buf).map_err(agent_error)?;
    memory_file::write_atomic(path, buf.get(..n).unwrap_or_default())?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use lense_core::distance::Distance;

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

    #[test]
    fn save_load_round_trip_keeps_answers() {
        let knn = KnnParams {
            k: 3,
            distance: Distance::Motyka,
            unknown_threshold: None,
        };
        let members = [(Descriptor::ALL[0], knn), (Descriptor::ALL[1], knn)];
        let mut agent = new_agent(&members, AgentConfig::default()).unwrap();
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
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("agent.lense");
        save(&path, &agent).unwrap();
        let mut back = load(&path).unwrap();
        for q in [cylinder(0.03, 0.115), cylinder(0.125, 0.01)] {
            assert_eq!(
                agent.ask(&q).unwrap().verdict,
                back.ask(&q).unwrap().verdict
            );
        }
        assert_eq!(back.labels().find("plate"), agent.labels().find("plate"));
    }

    #[test]
    fn corrupt_file_is_refused_and_left_alone() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("agent.lense");
        let agent = new_agent(
            &[(Descriptor::ALL[0], KnnParams::default())],
            AgentConfig::default(),
        )
        .unwrap();
        save(&path, &agent).unwrap();
        let mut bytes = std::fs::read(&path).unwrap();
        let last = bytes.len() - 1;
        bytes[last] ^= 0xFF;
        std::fs::write(&path, &bytes).unwrap();
        let err = load(&path).err().unwrap().to_string();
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
}
