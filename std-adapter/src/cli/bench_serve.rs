//! `lense bench serve`: the recognition service under load on loopback beside the same work
//! without it, in one run ([`lense::serve::bench`]); this file parses and prints.

use std::path::PathBuf;
use std::time::Duration;

use anyhow::Context as _;
use lense::serve::bench::{self, LoadOptions};

/// Arguments of `lense bench serve`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The dataset of object views [default: `$LENSE_SHARED/datasets/restaurant`, else
    /// `../shared/datasets/restaurant`].
    #[arg(long)]
    dataset: Option<PathBuf>,
    /// Clients recognising at once.
    #[arg(long, default_value_t = 16)]
    clients: usize,
    /// Clients teaching meanwhile.
    #[arg(long, default_value_t = 4)]
    teachers: usize,
    /// Milliseconds a teaching client waits between teaches.
    #[arg(long, default_value_t = 500)]
    teach_pause_ms: u64,
    /// Seconds of load (the run stops by itself).
    #[arg(long, default_value_t = 30.0)]
    seconds: f64,
    /// At most this many requests in all.
    #[arg(long, default_value_t = 100_000)]
    max_requests: usize,
    /// Views per category taught before the run.
    #[arg(long, default_value_t = 3)]
    per_category: usize,
    /// Views recognised without the service to measure the cost per object.
    #[arg(long, default_value_t = 100)]
    cost_sample: usize,
    /// The server's recognition workers [default: the number of CPUs].
    #[arg(long)]
    workers: Option<usize>,
}

/// Runs `lense bench serve`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let dataset = args.dataset.unwrap_or_else(|| {
        std::env::var_os("LENSE_SHARED")
            .map_or_else(|| PathBuf::from("../shared"), PathBuf::from)
            .join("datasets/restaurant")
    });
    let workdir = tempfile::tempdir().context("a folder for the run's memory")?;
    let options = LoadOptions {
        server: std::env::current_exe().context("the lense binary")?,
        dataset,
        workdir: workdir.path().to_owned(),
        recognisers: args.clients,
        teachers: args.teachers,
        teach_pause: Duration::from_millis(args.teach_pause_ms),
        duration: Duration::try_from_secs_f64(args.seconds)
            .ok()
            .with_context(|| format!("--seconds: {} is not a duration", args.seconds))?,
        max_requests: args.max_requests,
        taught_per_category: args.per_category,
        cost_sample: args.cost_sample,
        workers: args.workers.unwrap_or_else(|| {
            std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get)
        }),
    };
    let r = bench::run(&options)?;
    println!(
        "# {} categories, {} views taught, {} distinct views asked; {} recognising + {} \
         teaching clients (pause {} ms), {:.1} s",
        r.categories,
        r.taught,
        r.queries,
        options.recognisers,
        options.teachers,
        args.teach_pause_ms,
        r.wall_s
    );
    println!("| figure | value |\n|---|---|");
    println!(
        "| recognitions | {} ({} correct, {:.1} %) |",
        r.recognitions,
        r.correct,
        100.0 * r.correct as f64 / r.recognitions.max(1) as f64
    );
    println!("| teaches | {} |", r.teaches);
    println!("| errors | {} |", r.errors);
    println!("| throughput | {:.1} recognitions/s |", r.throughput());
    let [p50, p99, max] = r.recognition_ms;
    println!(
        "| recognition latency p50 / p99 / max | {p50:.1} / {p99:.1} / {max:.1} ms (p99/p50 {:.2}) |",
        p99 / p50
    );
    let [t50, t99, tmax] = r.teach_ms;
    println!("| teach latency p50 / p99 / max | {t50:.1} / {t99:.1} / {tmax:.1} ms |");
    let [rss0, rss_max, rss_end] = r.rss_kib;
    println!(
        "| server RSS start / max / end | {:.1} / {:.1} / {:.1} MiB |",
        rss0 as f64 / 1024.0,
        rss_max as f64 / 1024.0,
        rss_end as f64 / 1024.0
    );
    println!(
        "| server CPU per request | {:.2} ms |",
        r.server_cpu_per_request_ms()
    );
    println!(
        "| without the service: CPU per object (parse + describe + recognise, 1 thread) | {:.2} ms |",
        r.cost_ms
    );
    println!(
        "| ideal throughput ({} cores / cost) | {:.1} /s |",
        r.cores,
        r.ideal_throughput()
    );
    println!(
        "| ideal / measured throughput (goal ≤ 1.3) | {:.2} |",
        r.ideal_throughput() / r.throughput()
    );
    if let Some(e) = &r.first_error {
        println!("first error: {e}");
    }
    if r.errors > 0 {
        anyhow::bail!("{} requests failed", r.errors);
    }
    Ok(())
}
