//! Loading the Restaurant object dataset (1200 binary PCD views in 20 `.tar.xz` archives):
//! lense's PCD reader against pcd-rs on the same in-memory files, sequentially and on all
//! cores, plus lense's end-to-end parallel `Dataset::load_all` (archive decoding included).
//!
//! `cargo bench -p lense --bench load [-- DATASET_PATH]` (default `../shared/datasets/restaurant`,
//! or `$LENSE_SHARED/datasets/restaurant`). Prints the median of 5 runs of each.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a failed unwrap is a failed test

use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::Context;
use lense::dataset::{Dataset, Layout};
use lense::io::pcd;
use lense_core::Point;
use rayon::prelude::*;

const RUNS: usize = 5;

/// The median wall time of `RUNS` calls of `f` (and its last result).
fn median<T>(mut f: impl FnMut() -> anyhow::Result<T>) -> anyhow::Result<(Duration, T)> {
    let mut times = Vec::with_capacity(RUNS);
    let mut last = None;
    for _ in 0..RUNS {
        let start = Instant::now();
        last = Some(f()?);
        times.push(start.elapsed());
    }
    times.sort();
    Ok((times[RUNS / 2], last.context("no run")?))
}

/// One view through pcd-rs's dynamic reader, converted to the same points lense produces.
fn pcd_rs_points(bytes: &[u8]) -> anyhow::Result<Vec<Point>> {
    let reader = pcd_rs::DynReader::from_bytes(bytes)?;
    reader
        .map(|record| {
            let record = record?;
            let value = |i: usize| {
                record
                    .0
                    .get(i)
                    .and_then(|f| f.to_value::<f32>())
                    .context("no float field")
            };
            let rgb = record
                .0
                .get(3)
                .and_then(|f| f.to_value::<u32>())
                .context("no rgb field")?;
            let [b, g, r, _] = rgb.to_le_bytes();
            Ok(Point::xyz_rgb(value(0)?, value(1)?, value(2)?, r, g, b))
        })
        .collect()
}

fn lense_points(bytes: &[u8]) -> anyhow::Result<Vec<Point>> {
    Ok(pcd::parse(bytes)?.points)
}

fn main() -> anyhow::Result<()> {
    let path = std::env::args()
        .skip(1)
        .find(|a| !a.starts_with("--"))
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            let shared = std::env::var_os("LENSE_SHARED")
                .map(PathBuf::from)
                .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared"));
            shared.join("datasets/restaurant")
        });
    let dataset = Dataset::open(&path, Layout::Auto)?;
    let bytes = dataset.read_all_bytes()?;
    let megabytes = bytes.iter().map(Vec::len).sum::<usize>() as f64 / 1e6;
    println!(
        "{}: {} views, {megabytes:.1} MB of PCD, rayon threads {}",
        path.display(),
        bytes.len(),
        rayon::current_num_threads()
    );

    let (lense_seq, a) = median(|| {
        bytes
            .iter()
            .map(|b| lense_points(b))
            .collect::<anyhow::Result<Vec<_>>>()
    })?;
    let (pcdrs_seq, b) = median(|| {
        bytes
            .iter()
            .map(|b| pcd_rs_points(b))
            .collect::<anyhow::Result<Vec<_>>>()
    })?;
    anyhow::ensure!(a == b, "the two readers disagree");
    let points: usize = a.iter().map(Vec::len).sum();
    let (lense_par, _) = median(|| {
        bytes
            .par_iter()
            .map(|b| lense_points(b))
            .collect::<anyhow::Result<Vec<_>>>()
    })?;
    let (pcdrs_par, _) = median(|| {
        bytes
            .par_iter()
            .map(|b| pcd_rs_points(b))
            .collect::<anyhow::Result<Vec<_>>>()
    })?;
    let (decode, _) = median(|| Ok(dataset.read_all_bytes()?))?;
    let (load_all, _) = median(|| Ok(dataset.load_all()?))?;

    let ms = |d: Duration| d.as_secs_f64() * 1e3;
    println!("{points} points; median of {RUNS} runs");
    println!("| what | lense | pcd-rs 0.13 | lense / pcd-rs |");
    println!("|---|---:|---:|---:|");
    for (what, ours, peer) in [
        ("parse 1200 views, 1 thread", lense_seq, pcdrs_seq),
        ("parse 1200 views, all threads", lense_par, pcdrs_par),
    ] {
        println!(
            "| {what} | {:.1} ms | {:.1} ms | {:.3} |",
            ms(ours),
            ms(peer),
            ours.as_secs_f64() / peer.as_secs_f64()
        );
    }
    println!(
        "| decode the 20 .tar.xz (xz + tar) | {:.1} ms | | |",
        ms(decode)
    );
    println!(
        "| Dataset::load_all (decode + parse, parallel) | {:.1} ms | | |",
        ms(load_all)
    );
    Ok(())
}
