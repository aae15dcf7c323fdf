//! Learning from object views for a lifetime (paper §3.2): distance functions, instance
//! memories, the k-NN learner, unknown-object calibration, the ensemble's fusion of its
//! members' answers, category names, the agent that is taught, asked and corrected, its
//! checksummed persistence, memories kept in flash, and quantised instances.

pub mod agent;
pub mod distance;
pub mod ensemble;
pub mod flash;
pub mod knn;
pub mod labels;
pub mod learner;
pub mod memory;
pub mod persist;
pub mod quantize;
pub mod unknown;
