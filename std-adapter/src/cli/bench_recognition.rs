//! `lense bench-recognition DATASET --method M ... [--memory 100,1000,10000]`: the
//! per-object recognition latency of each method (paper §3.2: the object's representations,
//! then every member's k-NN over its memory and the majority vote) against memory size.
//!
//! The memory of each size is filled with the dataset's own views (their features computed
//! once, the deep ones possibly from `--embedding-cache`), cycled when the size exceeds the
//! dataset. Each query is a view spread evenly over the dataset; its representations are
//! computed afresh on the calling thread without any cache, as for an object the robot has
//! just seen, then the agent answers it. A representation shared by several members is
//! computed once. Reported per method and memory size: median descriptor time, median
//! k-NN + vote time, their sum, and the sum's ratio to the first method's (the peer of the
//! same run); then the scan itself: nanoseconds per stored instance per member, the bytes
//! of stored instances the k-NN reads per query over its time, and beside it, measured in
//! the same run on a buffer of the same size, the machine's streaming read bandwidth (a sum
//! of f32 with eight accumulators, [`stream_time`]), the peer the scan is held to.

use super::eval::{DataArgs, clean_features, load};
use anyhow::Context;
use lense::{
    eval::{build_agent, features},
    io::PointCloud,
    representation::ViewRepresentation,
};
use lense_core::Storage as _;
use std::io::Write;
use std::time::{Duration, Instant};

/// Arguments of `lense bench-recognition`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    data: DataArgs,
    /// Memory sizes (stored instances per member) to time.
    #[arg(long, value_delimiter = ',', default_values_t = [100, 1000, 10000])]
    memory: Vec<usize>,
    /// Query objects timed per method and memory size.
    #[arg(long, default_value_t = 20)]
    queries: usize,
}

/// One row of the result table.
struct Row {
    method: String,
    memory: usize,
    /// Members of the method.
    members: usize,
    /// Bytes of stored instances one query's k-NN reads (every member's records).
    bytes: usize,
    describe: Duration,
    knn: Duration,
    /// Median times to stream `bytes` from memory once (the bandwidth peers).
    stream: Stream,
}

/// The bandwidth peers' times to read a buffer once ([`stream_time`]).
#[derive(Debug, Clone, Copy)]
struct Stream {
    /// As one stream, summed with eight independent accumulators (so the loop is bound by
    /// memory, not by the latency of one sum).
    one: Duration,
    /// As four quarters side by side, the k-NN scan's own pattern: four streams read main
    /// memory, and hide the latency of a cache, better than one.
    quarters: Duration,
}

/// Runs `lense bench-recognition`.
pub fn run(args: Args) -> anyhow::Result<()> {
    anyhow::ensure!(args.queries > 0, "--queries must be at least 1");
    anyhow::ensure!(
        args.memory.iter().all(|&n| n > 0),
        "memory sizes must be at least 1"
    );
    let loaded = load(&args.data)?;
    let computed = clean_features(&args.data, &loaded)?;
    let set = &computed.set;
    // The same representations again, without the embedding cache.
    let (_, fresh) = features::prepare(
        &loaded.methods,
        &args.data.defaults(),
        &args.data.context(false),
    )?;
    let items = set.items();
    anyhow::ensure!(!items.is_empty(), "the dataset has no describable view");
    let queries: Vec<(usize, usize)> = (0..args.queries)
        .filter_map(|q| items.get(q * items.len() / args.queries).copied())
        .collect();
    // describe[r][q]: time to compute representation r of query q.
    let mut describe = vec![Vec::new(); fresh.len()];
    for &(c, v) in &queries {
        let kept = computed.kept.get(c).and_then(|k| k.get(v));
        let cloud = kept
            .and_then(|&i| loaded.clouds.get(c)?.get(i))
            .context("query view missing from the loaded clouds")?;
        for (r, representation) in fresh.iter().enumerate() {
            describe[r].push(time_describe(representation, cloud)?);
        }
    }
    let mut rows = Vec::new();
    for method in &loaded.methods {
        let mut used: Vec<usize> = Vec::new();
        for m in &method.members {
            let r = set
                .representation_index(&m.representation)
                .context("method representation not computed")?;
            if !used.contains(&r) {
                used.push(r);
            }
        }
        let per_query: Vec<Duration> = (0..queries.len())
            .map(|q| used.iter().filter_map(|&r| describe[r].get(q)).sum())
            .collect();
        for &size in &args.memory {
            let mut agent = build_agent(set, method)?;
            for i in 0..size {
                let (c, v) = items[i % items.len()];
                let view = set.view((c, v)).context("memory view")?;
                let name = set.categories().get(c).context("category")?;
                agent.teach(name, &[view])?;
            }
            let mut knn = Vec::with_capacity(queries.len());
            for &item in &queries {
                let view = set.view(item).context("query view")?;
                let start = Instant::now();
                std::hint::black_box(agent.ask(view)?);
                knn.push(start.elapsed());
            }
            let learners = &agent.members().0;
            let bytes = learners
                .iter()
                .map(|l| {
                    let record = l.memory.quantization().record_len(l.memory.dim());
                    record.unwrap_or(0) * l.memory.len()
                })
                .sum();
            rows.push(Row {
                method: method.name(),
                memory: size,
                members: learners.len(),
                bytes,
                describe: median(per_query.clone()),
                knn: median(knn),
                stream: stream_time(bytes, queries.len()),
            });
        }
    }
    let table = render(&rows, queries.len());
    print!("{table}");
    if let Some(dir) = &args.data.out {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        let path = dir.join("recognition_latency.md");
        let mut f =
            std::fs::File::create(&path).with_context(|| format!("creating {}", path.display()))?;
        f.write_all(table.as_bytes())
            .with_context(|| format!("writing {}", path.display()))?;
        println!("results written to {}", path.display());
    }
    Ok(())
}

/// Time to compute one representation of `cloud` on this thread.
fn time_describe(
    representation: &ViewRepresentation,
    cloud: &PointCloud,
) -> anyhow::Result<Duration> {
    let start = Instant::now();
    std::hint::black_box(representation.describe(&cloud.points, cloud.viewpoint)?);
    Ok(start.elapsed())
}

/// Medians over `reps` of the time to read `bytes` of f32 once, both ways of [`Stream`].
fn stream_time(bytes: usize, reps: usize) -> Stream {
    let buffer = vec![1.0f32; bytes / 4];
    let one_stream = |buffer: &[f32]| {
        let mut lanes = [0.0f32; 8];
        let chunks = buffer.chunks_exact(8);
        let rest: f32 = chunks.remainder().iter().sum();
        for chunk in chunks {
            for (lane, x) in lanes.iter_mut().zip(chunk) {
                *lane += x;
            }
        }
        lanes.iter().sum::<f32>() + rest
    };
    let quarters = |buffer: &[f32]| {
        let quarter = buffer.len() / 4 / 8 * 8;
        let (a, rest) = buffer.split_at(quarter);
        let (b, rest) = rest.split_at(quarter);
        let (c, rest) = rest.split_at(quarter);
        let (d, rest) = rest.split_at(quarter);
        let mut lanes = [0.0f32; 8];
        let streams = a.chunks_exact(8).zip(b.chunks_exact(8));
        for ((a, b), (c, d)) in streams.zip(c.chunks_exact(8).zip(d.chunks_exact(8))) {
            for (i, lane) in lanes.iter_mut().enumerate() {
                *lane += (a[i] + b[i]) + (c[i] + d[i]);
            }
        }
        lanes.iter().sum::<f32>() + one_stream(rest)
    };
    let time = |read: &dyn Fn(&[f32]) -> f32| {
        let times = (0..reps.max(1)).map(|_| {
            let start = Instant::now();
            std::hint::black_box(read(std::hint::black_box(&buffer)));
            start.elapsed()
        });
        median(times.collect())
    };
    Stream {
        one: time(&one_stream),
        quarters: time(&quarters),
    }
}

fn median(mut times: Vec<Duration>) -> Duration {
    times.sort();
    times.get(times.len() / 2).copied().unwrap_or_default()
}

/// The Markdown table of `rows`; the ratio is against the first method at the same size.
/// The scan columns: ns per stored instance per member, GB/s of stored instances read, the
/// streaming bandwidth of the same bytes read as one stream and as four, and the scan's
/// share of each.
fn render(rows: &[Row], queries: usize) -> String {
    let ms = |d: Duration| d.as_secs_f64() * 1e3;
    let gb_per_s = |bytes: usize, d: Duration| bytes as f64 / d.as_secs_f64().max(1e-12) / 1e9;
    let mut out = format!(
        "medians over {queries} queries, one thread\n\n\
         | method | memory | descriptors (ms) | k-NN + vote (ms) | total (ms) | total vs first \
         | ns per instance per member | scan GB/s | one stream GB/s | four streams GB/s \
         | scan / one stream | scan / four streams |\n\
         |---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n"
    );
    for row in rows {
        let total = ms(row.describe + row.knn);
        let peer = rows
            .iter()
            .find(|p| p.memory == row.memory)
            .map_or(total, |p| ms(p.describe + p.knn));
        let per_instance =
            row.knn.as_secs_f64() * 1e9 / (row.memory * row.members.max(1)).max(1) as f64;
        let scan = gb_per_s(row.bytes, row.knn);
        let one = gb_per_s(row.bytes, row.stream.one);
        let four = gb_per_s(row.bytes, row.stream.quarters);
        out.push_str(&format!(
            "| {} | {} | {:.3} | {:.3} | {:.3} | {:.2} | {:.1} | {:.2} | {:.2} | {:.2} | {:.2} \
             | {:.2} |\n",
            row.method,
            row.memory,
            ms(row.describe),
            ms(row.knn),
            total,
            total / peer,
            per_instance,
            scan,
            one,
            four,
            scan / one,
            scan / four
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_ratios_are_against_the_first_method_at_each_size() {
        let ms = Duration::from_millis;
        let row = |method: &str, memory, members, d, k| Row {
            method: method.into(),
            memory,
            members,
            // 1 000 bytes per instance per member.
            bytes: memory * members * 1000,
            describe: ms(d),
            knn: ms(k),
            stream: Stream {
                one: ms(1),
                quarters: Duration::from_micros(500),
            },
        };
        let rows = [
            row("good", 100, 1, 1, 1),
            row("good", 1000, 1, 1, 3),
            row("ens", 100, 2, 4, 4),
            row("ens", 1000, 2, 4, 12),
        ];
        let table = render(&rows, 5);
        assert!(table.starts_with("medians over 5 queries"));
        // 4 ms over 100 × 2 instances: 20 000 ns each; 200 000 bytes in 4 ms: 0.05 GB/s,
        // streamed in 1 ms (one stream): 0.20 GB/s, in 0.5 ms (four): 0.40 GB/s.
        let line = |cells: &str| {
            assert!(table.contains(cells), "{cells} not in\n{table}");
        };
        line(
            "| ens | 100 | 4.000 | 4.000 | 8.000 | 4.00 | 20000.0 | 0.05 | 0.20 | 0.40 | 0.25 | 0.12 |",
        );
        line(
            "| ens | 1000 | 4.000 | 12.000 | 16.000 | 4.00 | 6000.0 | 0.17 | 2.00 | 4.00 | 0.08 | 0.04 |",
        );
        line(
            "| good | 1000 | 1.000 | 3.000 | 4.000 | 1.00 | 3000.0 | 0.33 | 1.00 | 2.00 | 0.33 | 0.17 |",
        );
        assert!(table.contains("| scan / one stream | scan / four streams |\n|---|"));
    }

    #[test]
    fn median_of_odd_even_and_empty() {
        let ms = Duration::from_millis;
        assert_eq!(median(vec![ms(3), ms(1), ms(2)]), ms(2));
        assert_eq!(median(vec![ms(4), ms(1), ms(3), ms(2)]), ms(3));
        assert_eq!(median(Vec::new()), Duration::ZERO);
    }
}
