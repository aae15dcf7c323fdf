//! Handcrafted global descriptors of an object view (paper §3.1; spec `descriptors.md`).
//!
//! Each descriptor module has a params struct, its output length, a `scratch_len` telling
//! the caller how much working memory a cloud of n points needs, and a `describe` function
//! that writes into a caller buffer. Nothing allocates.

pub mod esf;
pub mod good;
pub mod grsd;
pub mod vfh;
