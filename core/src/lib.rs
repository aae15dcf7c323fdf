//! # lense-core
//!
//! The embedded heart of lense (Kasaei & Xiong, "Lifelong Ensemble Learning based on
//! Multiple Representations for Few-Shot Object Recognition"): point clouds, handcrafted
//! global descriptors, fixed-capacity instance memories, k-NN, ensemble voting and the
//! lifelong agent, all `no_std` and without a heap.
//!
//! Every function that needs working memory takes it from the caller; every capacity is a
//! const generic or the length of a caller buffer, and exceeding it returns an [`Error`].
#![no_std]
#![forbid(unsafe_code)]
#![deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

#[cfg(test)]
extern crate std;

pub mod descriptor;
pub mod error;
pub mod geometry;
pub mod learning;
pub mod representation;

pub use error::Error;
pub use geometry::cloud::{Cloud, Point};
