//! # lense
//!
//! lense on a host: the `no_std` core ([`lense_core`], re-exported as [`core`]) plus
//! Vec-backed conveniences, point-cloud and dataset I/O, CNN embeddings and the paper's
//! evaluations. The `lense` binary is a thin command line over this library.

pub use lense_core as core;
pub mod agent_file;
pub mod dataset;
pub mod deep;
pub mod demo;
pub mod eval;
pub mod io;
pub mod memory;
pub mod memory_file;
pub mod perturb;
pub mod representation;
pub mod scene;
pub mod surface;
pub mod synth;
