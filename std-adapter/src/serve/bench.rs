//! `lense bench serve`: the service under load on loopback, and in the same run the cost of
//! the same work without it. A memory is taught the first views of every category of a
//! dataset; `lense serve` is started on it as its own process; `recognisers` clients post
//! the other views to `/v1/recognize` while `teachers` clients post teaches, until the
//! duration or the request bound ends the run. Reported: throughput, latency percentiles,
//! errors, the server's resident memory and CPU over the run, and — measured in this process
//! before the load, one thread — the CPU per object of parsing, describing and recognising a
//! view with the same memory, so that the service's overhead is a ratio of two figures of one
//! run (the goal: throughput within 1.3× of `cores / cost`).

use std::io::{BufRead as _, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use anyhow::{Context as _, bail};
use lense_core::AgentConfig;

use crate::agent;
use crate::dataset::{Dataset, Layout};
use crate::representation::Context;

/// What a load run does.
#[derive(Debug, Clone)]
pub struct LoadOptions {
    /// The `lense` binary to start `serve` with.
    pub server: PathBuf,
    /// The dataset of object views.
    pub dataset: PathBuf,
    /// Folder for the run's memory file.
    pub workdir: PathBuf,
    /// Clients recognising.
    pub recognisers: usize,
    /// Clients teaching.
    pub teachers: usize,
    /// Pause of a teaching client between teaches.
    pub teach_pause: Duration,
    /// How long the load lasts at most.
    pub duration: Duration,
    /// At most this many requests in all.
    pub max_requests: usize,
    /// Views per category taught before the run.
    pub taught_per_category: usize,
    /// Views recognised in process to measure the cost without the service.
    pub cost_sample: usize,
    /// The server's recognition workers (`lense serve --workers`).
    pub workers: usize,
}

/// What a load run measured.
#[derive(Debug, Clone, Default)]
pub struct LoadReport {
    /// Categories and instances per member in the memory at the start.
    pub categories: usize,
    /// Views taught before the run.
    pub taught: usize,
    /// Distinct views the recognisers post.
    pub queries: usize,
    /// Recognitions answered 200.
    pub recognitions: usize,
    /// Of them, naming the view's category.
    pub correct: usize,
    /// Teaches answered 200.
    pub teaches: usize,
    /// Requests that failed (any status but 200, or no answer).
    pub errors: usize,
    /// The first error seen.
    pub first_error: Option<String>,
    /// Wall time of the load, seconds.
    pub wall_s: f64,
    /// Recognition latency percentiles (50, 99, max), ms.
    pub recognition_ms: [f64; 3],
    /// Teach latency percentiles (50, 99, max), ms.
    pub teach_ms: [f64; 3],
    /// Server resident memory at the start of the load, its maximum, and at the end, KiB.
    pub rss_kib: [u64; 3],
    /// Server CPU (user + system) during the load, seconds.
    pub server_cpu_s: f64,
    /// In process, one thread: CPU per object of parse + describe + recognise, ms.
    pub cost_ms: f64,
    /// Cores the machine has.
    pub cores: usize,
}

impl LoadReport {
    /// Recognitions per second.
    pub fn throughput(&self) -> f64 {
        self.recognitions as f64 / self.wall_s.max(1e-9)
    }

    /// Recognitions per second if every core did nothing but recognise at `cost_ms`.
    pub fn ideal_throughput(&self) -> f64 {
        self.cores as f64 * 1e3 / self.cost_ms.max(1e-9)
    }

    /// Server CPU per request (recognitions and teaches), ms.
    pub fn server_cpu_per_request_ms(&self) -> f64 {
        self.server_cpu_s * 1e3 / ((self.recognitions + self.teaches).max(1) as f64)
    }
}

/// The `p`-quantile (0..=1) of sorted `v`, nearest rank.
fn quantile(v: &[f64], p: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let rank = ((p * v.len() as f64).ceil() as usize).clamp(1, v.len());
    v[rank - 1]
}

fn percentiles(mut v: Vec<f64>) -> [f64; 3] {
    v.sort_by(f64::total_cmp);
    [quantile(&v, 0.5), quantile(&v, 0.99), quantile(&v, 1.0)]
}

/// `VmRSS` (KiB) and user + system CPU seconds of process `pid`.
fn usage(pid: u32) -> Option<(u64, f64)> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let rss = status
        .lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))?
        .trim()
        .trim_end_matches("kB")
        .trim()
        .parse()
        .ok()?;
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // Fields after the command name (which may hold spaces): utime is 14th, stime 15th.
    let rest = stat.rsplit_once(')')?.1;
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let ticks: f64 = fields.get(11)?.parse::<f64>().ok()? + fields.get(12)?.parse::<f64>().ok()?;
    Some((rss, ticks / USER_HZ))
}

/// Clock ticks per second of `/proc/PID/stat`: Linux's USER_HZ, 100 on every architecture
/// it exposes to user space (`sysconf(_SC_CLK_TCK)`).
const USER_HZ: f64 = 100.0;

/// A started `lense serve` and its address.
struct ServerProcess {
    child: Child,
    base: String,
}

impl Drop for ServerProcess {
    fn drop(&mut self) {
        self.child.kill().ok();
        self.child.wait().ok();
    }
}

fn start_server(options: &LoadOptions, memory: &Path) -> anyhow::Result<ServerProcess> {
    let mut child = Command::new(&options.server)
        .arg("serve")
        .arg("--memory")
        .arg(memory)
        .args(["--addr", "127.0.0.1:0", "--workers"])
        .arg(options.workers.to_string())
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .spawn()
        .with_context(|| format!("starting {} serve", options.server.display()))?;
    let stdout = child.stdout.take().context("the server's output")?;
    let mut line = String::new();
    BufReader::new(stdout).read_line(&mut line)?;
    let base = line
        .split_whitespace()
        .find_map(|w| w.strip_prefix("http://"))
        .map(|a| format!("http://{}", a.trim_end_matches('/')));
    match base {
        Some(base) => Ok(ServerProcess { child, base }),
        None => bail!("the server did not start: `{}`", line.trim()),
    }
}

/// Shared tallies of the clients.
#[derive(Default)]
struct Tally {
    recognition_ms: Vec<f64>,
    teach_ms: Vec<f64>,
    correct: usize,
    errors: usize,
    first_error: Option<String>,
}

impl Tally {
    fn error(&mut self, what: String) {
        self.errors += 1;
        self.first_error.get_or_insert(what);
    }
}

/// Runs the load (module documentation).
pub fn run(options: &LoadOptions) -> anyhow::Result<LoadReport> {
    let dataset = Dataset::open(&options.dataset, Layout::Auto)?;
    let bytes = dataset.read_all_bytes()?;
    let views = dataset.views();
    // The first views of each category are taught; the others are asked.
    let mut taught_of: std::collections::HashMap<&str, usize> = Default::default();
    let (mut lessons, mut queries) = (Vec::new(), Vec::new());
    for (view, body) in views.iter().zip(&bytes) {
        let n = taught_of.entry(view.category.as_str()).or_default();
        *n += 1;
        if *n <= options.taught_per_category {
            lessons.push((view.category.as_str(), body));
        } else {
            queries.push((view.category.clone(), body.clone()));
        }
    }
    if queries.is_empty() {
        bail!(
            "{}: no views left to ask after teaching",
            options.dataset.display()
        );
    }
    let memory = options.workdir.join("bench-serve.lense");
    let context = Context::default();
    let mut agent = agent::new_agent(&agent::default_members()?, AgentConfig::default(), &context)?;
    for (category, body) in &lessons {
        let (cloud, _) = super::service::parse_view(body).map_err(|e| anyhow::anyhow!("{e}"))?;
        agent.teach(category, &[cloud.points.as_slice()])?;
    }
    agent::save(&memory, &agent)?;

    // The cost without the service: parse, describe and recognise, one thread.
    let sample = options.cost_sample.clamp(1, queries.len());
    let thread_cpu = || cpu_time::ThreadTime::try_now().map(|t| t.as_duration());
    let started = thread_cpu()?;
    for (_, body) in queries.iter().take(sample) {
        let (cloud, _) = super::service::parse_view(body).map_err(|e| anyhow::anyhow!("{e}"))?;
        agent.ask(&cloud.points)?;
    }
    let cost_ms = (thread_cpu()? - started).as_secs_f64() * 1e3 / sample as f64;

    let server = start_server(options, &memory)?;
    let pid = server.child.id();
    let (rss0, cpu0) = usage(pid).context("reading the server's /proc entry")?;
    let tally = Arc::new(Mutex::new(Tally::default()));
    let requests = Arc::new(AtomicUsize::new(0));
    let rss = Arc::new(Mutex::new((rss0, rss0)));
    let queries = Arc::new(queries);
    let began = Instant::now();
    let deadline = began + options.duration;
    let going = |requests: &AtomicUsize| {
        Instant::now() < deadline && requests.fetch_add(1, Ordering::Relaxed) < options.max_requests
    };
    std::thread::scope(|s| {
        for c in 0..options.recognisers {
            let (tally, requests, queries, base) = (&tally, &requests, &queries, &server.base);
            s.spawn(move || {
                let client = client();
                let url = format!("{base}/v1/recognize");
                let mut i = c * 7919;
                while going(requests) {
                    let (category, body) = &queries[i % queries.len()];
                    i += 1;
                    let t = Instant::now();
                    let answer = post(&client, &url, body);
                    let ms = t.elapsed().as_secs_f64() * 1e3;
                    let mut tally = tally
                        .lock()
                        .unwrap_or_else(std::sync::PoisonError::into_inner);
                    match answer {
                        Ok(json) => {
                            tally.recognition_ms.push(ms);
                            if json["label"].as_str() == Some(category.as_str()) {
                                tally.correct += 1;
                            }
                        }
                        Err(e) => tally.error(e),
                    }
                }
            });
        }
        for c in 0..options.teachers {
            let (tally, requests, queries, base) = (&tally, &requests, &queries, &server.base);
            s.spawn(move || {
                let client = client();
                let mut i = c * 104_729 + 13;
                while going(requests) {
                    let (category, body) = &queries[i % queries.len()];
                    i += 1;
                    let url = format!("{base}/v1/teach?label={category}");
                    let t = Instant::now();
                    let answer = post(&client, &url, body);
                    let ms = t.elapsed().as_secs_f64() * 1e3;
                    match answer {
                        Ok(_) => tally
                            .lock()
                            .unwrap_or_else(std::sync::PoisonError::into_inner)
                            .teach_ms
                            .push(ms),
                        Err(e) => tally
                            .lock()
                            .unwrap_or_else(std::sync::PoisonError::into_inner)
                            .error(e),
                    }
                    std::thread::sleep(options.teach_pause);
                }
            });
        }
        let rss = &rss;
        s.spawn(move || {
            while Instant::now() < deadline {
                if let Some((now, _)) = usage(pid) {
                    let mut r = rss
                        .lock()
                        .unwrap_or_else(std::sync::PoisonError::into_inner);
                    *r = (r.0.max(now), now);
                }
                std::thread::sleep(Duration::from_millis(250));
            }
        });
    });
    let wall_s = began.elapsed().as_secs_f64();
    let (rss_end, cpu1) = usage(pid).context("reading the server's /proc entry")?;
    drop(server);
    let tally = std::mem::take(
        &mut *tally
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner),
    );
    let (rss_max, _) = *rss
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    std::fs::remove_file(&memory).ok();
    Ok(LoadReport {
        categories: dataset.categories().len(),
        taught: lessons.len(),
        queries: queries.len(),
        recognitions: tally.recognition_ms.len(),
        correct: tally.correct,
        teaches: tally.teach_ms.len(),
        errors: tally.errors,
        first_error: tally.first_error,
        wall_s,
        recognition_ms: percentiles(tally.recognition_ms),
        teach_ms: percentiles(tally.teach_ms),
        rss_kib: [rss0, rss_max.max(rss_end), rss_end],
        server_cpu_s: cpu1 - cpu0,
        cost_ms,
        cores: std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get),
    })
}

fn client() -> ureq::Agent {
    ureq::Agent::config_builder()
        .http_status_as_error(false)
        .timeout_global(Some(Duration::from_secs(60)))
        .build()
        .into()
}

/// Posts `body`; the JSON answer of a 200, else what went wrong.
fn post(client: &ureq::Agent, url: &str, body: &[u8]) -> Result<serde_json::Value, String> {
    let response = client
        .post(url)
        .send(body)
        .map_err(|e| format!("{url}: {e}"))?;
    let status = response.status().as_u16();
    let text = response
        .into_body()
        .read_to_string()
        .map_err(|e| format!("{url}: {e}"))?;
    if status != 200 {
        return Err(format!("{url}: {status} {text}"));
    }
    serde_json::from_str(&text).map_err(|e| format!("{url}: {e}: {text}"))
}
