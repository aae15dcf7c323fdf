//! Subcommands of `lense`. Add one by writing `cli/<name>.rs` with `Args` and `run`, then a
//! variant here.

use clap::{Parser, Subcommand};

mod agent;
mod bench;
#[cfg(feature = "cnn")]
mod bench_deep;
mod bench_recognition;
mod bench_segmentation;
#[cfg(feature = "serve")]
mod bench_serve;
mod completions;
mod convert;
mod dataset;
mod demo;
mod describe;
#[cfg(feature = "cnn")]
mod embed;
mod eval;
mod memory;
mod options;
mod perturb;
mod scene;
mod segment;
#[cfg(feature = "serve")]
mod serve;
mod slurm;
mod synth;
#[cfg(not(feature = "cnn"))]
mod unbuilt;
mod views;

/// lense — lifelong ensemble learning for few-shot 3D object recognition.
#[derive(Debug, Parser)]
#[command(name = "lense", version, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// The main job: generate synthetic household objects, run open-ended and offline evaluations.
    Demo(demo::Args),
    /// Teach a category: store views (PCD/PLY) in the agent's memory file.
    Teach(agent::TeachArgs),
    /// Recognise views with the agent of a memory file (label or `unknown`).
    Recognize(agent::RecognizeArgs),
    /// Correct a wrong answer: store the view under its true category.
    Correct(agent::CorrectArgs),
    /// Print one global descriptor (GOOD, ESF, ...) of a view as a line of numbers.
    Describe(describe::Args),
    /// Benchmarks: lense's descriptors beside the PCL 1.13 peer, in the same run.
    #[command(subcommand_value_name = "WHAT")]
    Bench(bench::Args),
    /// Per-object recognition latency of each method against memory size (100 .. 10 000).
    BenchRecognition(bench_recognition::Args),
    /// Inspect memory files (what an agent has learnt).
    #[command(subcommand_value_name = "ACTION")]
    Memory(memory::Args),
    /// Render the synthetic RGB-D dataset (procedural objects or meshes) into PCD views.
    Synth(synth::Args),
    /// Print the CNN embedding of an object's orthographic views as one line of numbers.
    #[cfg(feature = "cnn")]
    Embed(embed::Args),
    /// Print the CNN embedding of an object's orthographic views (needs `--features cnn`).
    #[cfg(not(feature = "cnn"))]
    Embed(unbuilt::Args),
    /// Time view rendering and CNN embedding per object (deep representation benchmark).
    #[cfg(feature = "cnn")]
    BenchDeep(bench_deep::Args),
    /// Time view rendering and CNN embedding per object (needs `--features cnn`).
    #[cfg(not(feature = "cnn"))]
    BenchDeep(unbuilt::Args),
    /// Write an object's six orthographic views (depth/density and RGB) side by side as a PNG.
    Views(views::Args),
    /// Inspect a dataset of object views (layout, categories, views, points).
    #[command(subcommand_value_name = "ACTION")]
    Dataset(dataset::Args),
    /// Add Gaussian noise to a view or voxel-downsample it (robustness experiments).
    Perturb(perturb::Args),
    /// Convert a point cloud between PCD encodings and PLY (formats by file extension).
    Convert(convert::Args),
    /// Print shell completions for bash, zsh, fish, elvish or PowerShell.
    Completions(completions::CompletionsArgs),
    /// Print the manual page (or write one per command with `--out DIR`).
    Man(completions::ManArgs),
    /// Segment a frame and recognise every object with a memory (`unknown` until taught);
    /// `--teach INDEX=LABEL` teaches objects from the frame.
    Scene(scene::Args),
    /// Segment a whole RGB-D frame: the support plane and every object on it (JSON lines).
    Segment(segment::Args),
    /// The paper's evaluations: open-ended simulated user, offline k-fold and robustness.
    #[command(subcommand_value_name = "EVALUATION")]
    Eval(eval::Args),
    /// The recognition service and teaching page: HTTP + JSON API, memory kept loaded.
    #[cfg(feature = "serve")]
    Serve(serve::Args),
    /// Write (and with `--submit` submit) an evaluation as a Slurm job array of shards and a
    /// dependent merge job: `lense slurm --shards N --out DIR -- eval offline DATASET ...`.
    Slurm(slurm::Args),
}

/// `n` and the noun for it: "1 view", "2 views".
pub(crate) fn count(n: usize, one: &str, many: &str) -> String {
    format!("{n} {}", if n == 1 { one } else { many })
}

impl Cli {
    /// Runs the chosen subcommand.
    pub fn run(self) -> anyhow::Result<()> {
        match self.command {
            Command::Demo(args) => demo::run(args),
            Command::Describe(args) => describe::run(args),
            Command::Bench(args) => bench::run(args),
            Command::BenchRecognition(args) => bench_recognition::run(args),
            Command::Teach(args) => agent::teach(args),
            Command::Recognize(args) => agent::recognize(args),
            Command::Correct(args) => agent::correct(args),
            Command::Memory(args) => memory::run(args),
            Command::Synth(args) => synth::run(args),
            #[cfg(feature = "cnn")]
            Command::Embed(args) => embed::run(args),
            #[cfg(not(feature = "cnn"))]
            Command::Embed(_) => unbuilt::run("embed", "cnn"),
            #[cfg(feature = "cnn")]
            Command::BenchDeep(args) => bench_deep::run(args),
            #[cfg(not(feature = "cnn"))]
            Command::BenchDeep(_) => unbuilt::run("bench-deep", "cnn"),
            Command::Views(args) => views::run(args),
            Command::Dataset(args) => dataset::run(args),
            Command::Perturb(args) => perturb::run(args),
            Command::Convert(args) => convert::run(args),
            Command::Completions(args) => completions::completions(args),
            Command::Man(args) => completions::man(args),
            Command::Segment(args) => segment::run(args),
            Command::Scene(args) => scene::run(args),
            Command::Eval(args) => eval::run(args),
            #[cfg(feature = "serve")]
            Command::Serve(args) => serve::run(args),
            Command::Slurm(args) => slurm::run(args),
        }
    }
}
