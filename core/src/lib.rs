//! # lense-core
//!
//! The embedded heart of lense (Kasaei & Xiong, "Lifelong Ensemble Learning based on
//! Multiple Representations for Few-Shot Object Recognition"): an object view is described
//! by several representations, each feeding its own instance-based learner (a memory and
//! k-NN); the learners vote, and a person teaches, asks and corrects for the robot's whole
//! life with no retraining. All `no_std`, without a heap and without `unsafe`.
//!
//! | concept (paper) | module |
//! |---|---|
//! | points, clouds, local reference frame, neighbour search, normals, orthographic views (§3.1) | [`geometry`] |
//! | representations (§3.1) | [`representation`]: the trait; [`descriptor`]: GOOD, ESF, VFH, GRSD |
//! | distances, instance memories, k-NN, the ensemble vote, the lifelong agent, saving it (§3.2) | [`learning`] |
//!
//! Every function that needs working memory takes it from the caller; every capacity is a
//! const generic or the length of a caller buffer, checked once at construction, and
//! exceeding it returns an [`Error`]. The signature tells the memory cost.
//!
//! ## Teach, ask, correct
//!
//! An agent with GOOD and ESF learners, each a fixed-capacity memory of 8 views on the
//! stack, taught two categories from one view each and asked about a third view:
//!
//! ```
//! use lense_core::{
//!     Agent, AgentConfig, Esf, EsfParams, FixedMemory, Good, GoodParams, KnnParams, Learner,
//!     Member, Point,
//!     descriptor::{esf, good},
//! };
//!
//! // A box face and a thin rod, as a depth sensor 1 m away sees them (metres).
//! let slab: Vec<Point> = (0..400)
//!     .map(|i| Point::xyz((i % 20) as f32 * 0.004, (i / 20) as f32 * 0.003, 1.0 + (i % 7) as f32 * 1e-3))
//!     .collect();
//! let rod: Vec<Point> = (0..400)
//!     .map(|i| Point::xyz((i % 4) as f32 * 0.002, (i / 4) as f32 * 0.002, 1.0 + (i % 3) as f32 * 1e-3))
//!     .collect();
//!
//! const GOOD_DIM: usize = good::len(5);
//! let mut good = Learner::new(
//!     Good::new(GoodParams { bins: 5, ..GoodParams::default() })?,
//!     FixedMemory::<8, GOOD_DIM>::new(),
//!     KnnParams { k: 1, ..KnnParams::default() },
//!     [0.0; GOOD_DIM],
//! )?;
//! let mut scratch = vec![0u32; esf::SCRATCH_LEN];
//! let mut esf = Learner::new(
//!     Esf::new(EsfParams::default(), &mut scratch)?,
//!     FixedMemory::<8, { esf::LEN }>::new(),
//!     KnnParams { k: 1, ..KnnParams::default() },
//!     [0.0; esf::LEN],
//! )?;
//! let members: [&mut dyn Member<[Point], Error = lense_core::Error>; 2] = [&mut good, &mut esf];
//! // Up to 4 categories, names of up to 16 bytes.
//! let mut agent: Agent<[Point], _, 4, 16> = Agent::new(members, AgentConfig::default())?;
//!
//! agent.teach("box", &[&slab])?;
//! let rod_id = agent.teach("rod", &[&rod])?;
//! let answer = agent.ask(&rod[..380])?;
//! assert_eq!(answer.verdict.label, Some(rod_id));
//! assert_eq!(agent.labels().name(rod_id), Some("rod"));
//!
//! // A correction stores the view under its true category: no retraining.
//! agent.correct(&slab[..300], "box")?;
//! # Ok::<(), lense_core::Error>(())
//! ```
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

/// Whether wide has SIMD registers on this target (SSE on x86, NEON on AArch64, simd128 on
/// wasm), the cases its backends use. Elsewhere (the Cortex-M4F) an `f32x4` is four `f32`s
/// and its lane moves, more work than scalar code where the lanes are shuffled, so ESF's
/// voxel indexing takes a scalar path there. (The k-NN scan's lanes,
/// [`learning::distance::Distance::between_lanes`], only add lane to lane, four `f32`
/// operations there as they would be written by hand.)
pub(crate) const VECTOR: bool = cfg!(any(
    target_feature = "sse",
    all(target_feature = "neon", target_arch = "aarch64"),
    target_feature = "simd128"
));

pub use descriptor::{
    Esf, Good, Grsd, SurfaceScratch, Vfh, esf::EsfParams, good::GoodParams, grsd::GrsdParams,
};
pub use error::Error;
pub use geometry::cloud::{Cloud, Point};
pub use geometry::normals::NormalParams;
pub use learning::{
    agent::{Agent, AgentConfig, Members, Recognition},
    distance::Distance,
    ensemble::{Fusion, Verdict},
    flash::{FlashMemory, FlashRegion},
    knn::{Answer, KnnParams},
    labels::CategoryId,
    learner::{Learner, Member},
    memory::{EvictionPolicy, FixedMemory, Storage},
    persist::SavedState,
    quantize::{Features, Quantization},
    unknown::{Calibration, UnknownThreshold},
};
pub use representation::Representation;
