//! Memory images for a device: a host memory file of members the core can run, as the
//! core's saved state ([`lense_core::learning::persist`], the format the firmware saves and
//! loads) with each member named as the core's own representation names itself (`esf`,
//! `good`, `vfh`, `grsd`).
//!
//! A bare name in a saved state means the parameters the core's defaults give
//! ([`Spec::from_saved`]: `vfh` is `vfh(radius=0.03)`), which is what a firmware built on the
//! core's defaults describes with. A member with other parameters (`vfh(radius=0.006)`, the
//! host's default) would describe views differently on the device, and a member the core
//! has no representation for (the CNN, `deep`) cannot run there: both are refused, naming
//! the member.

use super::{MemoryFileError, memory_file};
use crate::representation::{Context, Spec};
use lense_core::learning::persist::SavedState;
use std::path::Path;

/// The core representation name a saved member runs as on a device, or why it cannot.
pub fn device_name(saved: &str) -> Result<&'static str, String> {
    let spec = Spec::from_saved(saved).map_err(|e| e.to_string())?;
    let Ok(device) = Spec::from_saved(spec.name()) else {
        return Err(format!(
            "`{}` has no representation in the core: it runs only on a host",
            spec.name()
        ));
    };
    if device != spec {
        return Err(format!(
            "the device describes `{}` as `{}`, this member is `{}`: teach with `{}`",
            spec.name(),
            device.full(),
            spec.full(),
            device.full()
        ));
    }
    Ok(spec.name())
}

/// The device image of the memory file `path`: its agent saved with every member named
/// by [`device_name`]. Fails, naming the member, when one cannot run on a device.
pub fn device_image(path: &Path) -> Result<Vec<u8>, MemoryFileError> {
    let bytes = memory_file::read_verified(path)?;
    let state = SavedState::parse(&bytes).map_err(|cause| MemoryFileError::Invalid {
        path: path.to_owned(),
        cause,
    })?;
    let mut names = Vec::new();
    for (index, m) in state.members().enumerate() {
        let name = device_name(m.header.name).map_err(|reason| MemoryFileError::NotForDevice {
            path: path.to_owned(),
            index,
            name: m.header.name.to_owned(),
            reason,
        })?;
        names.push(name);
    }
    let mut agent = super::load(path, &Context::default())?;
    for (learner, name) in agent.members_mut().0.iter_mut().zip(names) {
        learner.representation.set_name(name.to_owned());
    }
    let agent_error = |cause| MemoryFileError::Agent {
        path: path.to_owned(),
        cause,
    };
    let mut image = vec![0u8; agent.saved_len().map_err(agent_error)?];
    let n = agent.save(&mut image).map_err(agent_error)?;
    image.truncate(n);
    Ok(image)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn core_defaults_run_on_the_device_under_their_bare_names() {
        assert_eq!(device_name("vfh(radius=0.03)"), Ok("vfh"));
        assert_eq!(device_name("good(bins=9)"), Ok("good"));
        assert_eq!(device_name("esf(seed=1704067200)"), Ok("esf"));
        assert_eq!(device_name("vfh"), Ok("vfh"));
    }

    #[test]
    fn other_parameters_and_host_only_members_are_refused() {
        let e = device_name("vfh(radius=0.006)").unwrap_err();
        assert!(
            e.contains("`vfh(radius=0.03)`") && e.contains("`vfh(radius=0.006)`"),
            "{e}"
        );
        let e = device_name("good(bins=15)").unwrap_err();
        assert!(e.contains("good(bins=9)"), "{e}");
        let e = device_name("deep(model=models/efficientnet_lite0.toml)").unwrap_err();
        assert!(e.contains("runs only on a host"), "{e}");
    }
}
