//! # lense
//!
//! lense on a host: the `no_std` core ([`lense_core`]) plus Vec-backed conveniences,
//! point-cloud and dataset I/O, the registry of representations, CNN embeddings, the host
//! agent and its memory file, and the paper's evaluations. The `lense` binary is a thin
//! command line over this library.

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
pub mod surface;
pub mod synth;
pub mod view_limits;
