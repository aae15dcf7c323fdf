//! The host agent behind `lense teach / recognize / correct / memory show`: an ensemble of
//! learners over point-cloud views (paper §3.2), each a representation of the registry
//! ([`crate::representation`]) with its distance and k, kept in a *memory file* between runs.
//!
//! A memory file is the core's saved state ([`lense_core::learning::persist`]) written atomically
//! ([`memory_file`]). Each member is saved under its representation's full specification
//! (`good(bins=9)`, `deep(model=…,sha256=…,input=224,…)`), so loading rebuilds exactly that
//! member, and refuses, naming both, a model that is not the one the memory was made with.
//! A memory file written before parameters were recorded (members named `good`, `esf`,
//! `vfh`, `grsd`) loads with that release's defaults and is upgraded when saved again.
//! Views are taken in the sensor frame with the sensor at the origin, as PCD files store them.

pub mod device;
pub mod memory;
pub mod memory_file;
pub mod recognition;

pub use memory::{
    HOST_CATEGORIES, HOST_NAME_BYTES, HostAgent, HostLearner, HostMembers, VecMemory,
};
pub use memory_file::MemoryFileError;
pub use recognition::{MemberReport, RecognitionReport};

use crate::representation::{
    Context, MemberDefaults, MemberSpec, RepresentationError, Spec, ViewRepresentation,
    split_outside_parentheses,
};
use lense_core::{
    Point, Quantization, UnknownThreshold, learning::agent::AgentConfig,
    learning::learner::Learner, learning::persist::SavedState,
};
use std::path::Path;

/// A learner of the host agent: a registry representation over a Vec memory.
pub type ViewLearner = HostLearner<ViewRepresentation>;

/// The agent a memory file holds.
pub type ViewAgent = HostAgent<[Point], ViewLearner>;

/// The members of a memory created without naming any (`lense teach`, `lense scene
/// --teach`, the service's first teach): the handcrafted ensemble of paper §3.1.
pub const DEFAULT_MEMBERS: &str = "good+esf+vfh+grsd";

/// [`DEFAULT_MEMBERS`] parsed, with the paper's distance and k and thresholds calibrated
/// from the memory (`auto`, issue 11), so that an object far from everything is unknown.
pub fn default_members() -> Result<Vec<MemberSpec>, RepresentationError> {
    let defaults = MemberDefaults {
        unknown: UnknownThreshold::Auto,
        ..MemberDefaults::PAPER
    };
    let mut members = Vec::new();
    for item in split_outside_parentheses(DEFAULT_MEMBERS, '+') {
        members.extend(MemberSpec::parse_grid(item, &defaults)?);
    }
    Ok(members)
}

/// A new agent with one learner per member.
pub fn new_agent(
    members: &[MemberSpec],
    config: AgentConfig,
    context: &Context,
) -> Result<ViewAgent, RepresentationError> {
    let list = members
        .iter()
        .map(|m| learner(&m.spec()?, m.knn(), m.quantization, context))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(HostAgent::new(HostMembers(list), config)?)
}

fn learner(
    spec: &Spec,
    knn: lense_core::learning::knn::KnnParams,
    quantization: Quantization,
    context: &Context,
) -> Result<ViewLearner, RepresentationError> {
    let representation = spec.build(context)?;
    let dim = representation.dim();
    Ok(Learner::new(
        representation,
        VecMemory::quantized(dim, quantization),
        knn,
        vec![0.0; dim],
    )?)
}

/// Loads the agent saved in `path`, rebuilding each member from its saved specification
/// (deep members with the matching model among `context.models`, else the model config the
/// memory file names).
pub fn load(path: &Path, context: &Context) -> Result<ViewAgent, MemoryFileError> {
    from_bytes(path, &memory_file::read_verified(path)?, context)
}

/// The agent saved in `bytes`, the contents of the memory file `path` (named in errors), as
/// [`load`] rebuilds it.
pub fn from_bytes(
    path: &Path,
    bytes: &[u8],
    context: &Context,
) -> Result<ViewAgent, MemoryFileError> {
    let invalid = |cause| MemoryFileError::Invalid {
        path: path.to_owned(),
        cause,
    };
    let state = SavedState::parse(bytes).map_err(invalid)?;
    let mut members = Vec::new();
    let mut saved_names = Vec::new();
    for (index, m) in state.members().enumerate() {
        let name = m.header.name;
        let member_error = |cause| MemoryFileError::Member {
            path: path.to_owned(),
            index,
            name: name.to_owned(),
            cause: Box::new(cause),
        };
        let spec = Spec::from_saved(name).map_err(member_error)?;
        let mut learner =
            learner(&spec, m.header.knn, m.header.quantization, context).map_err(member_error)?;
        // The core checks that the saved member is this representation by name.
        learner.representation.set_name(name.to_owned());
        members.push(learner);
        saved_names.push(name.to_owned());
    }
    let agent_error = |cause| MemoryFileError::Agent {
        path: path.to_owned(),
        cause,
    };
    let mut agent = HostAgent::new(HostMembers(members), state.config).map_err(agent_error)?;
    agent.load(bytes).map_err(invalid)?;
    // Saved again, every member records its full specification.
    for learner in &mut agent.members_mut().0 {
        let full = learner.representation.resolved().full();
        learner.representation.set_name(full);
    }
    Ok(agent)
}

/// Saves `agent` into `path` atomically.
pub fn save(path: &Path, agent: &ViewAgent) -> Result<(), MemoryFileError> {
    memory_file::write_atomic(path, &to_bytes(path, agent)?)
}

/// The bytes of the memory file `path` (named in errors) that holds `agent`.
pub fn to_bytes(path: &Path, agent: &ViewAgent) -> Result<Vec<u8>, MemoryFileError> {
    let agent_error = |cause| MemoryFileError::Agent {
        path: path.to_owned(),
        cause,
    };
    let mut buf = vec![0u8; agent.saved_len().map_err(agent_error)?];
    let n = agent.save(&mut buf).map_err(agent_error)?;
    buf.truncate(n);
    Ok(buf)
}

/// Short labels for the members named `names` (their specifications without defaults and
/// derived values, `#2`… appended to repeats): `good`, `deep`, `deep#2`.
pub fn member_labels<'a>(names: impl IntoIterator<Item = &'a str>) -> Vec<String> {
    let mut labels: Vec<String> = Vec::new();
    for name in names {
        let base = Spec::from_saved(name).map_or_else(|_| name.to_string(), |s| s.short());
        let repeats = labels
            .iter()
            .filter(|l| l.split('#').next() == Some(base.as_str()))
            .count();
        labels.push(if repeats == 0 {
            base
        } else {
            format!("{base}#{}", repeats + 1)
        });
    }
    labels
}

#[cfg(test)]
mod tests;
