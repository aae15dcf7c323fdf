//! `lense serve --memory FILE`: the recognition service and the teaching page
//! ([`lense::serve`]); this file only parses the flags.

use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::Duration;

use anyhow::Context as _;
use lense::file_guard::DEFAULT_LOCK_TIMEOUT;
use lense::representation::Context;
use lense::serve::{self, Config, Options};

/// Arguments of `lense serve`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The agent's memory file (created by the first teach with good+esf+vfh+grsd).
    #[arg(long)]
    memory: PathBuf,
    /// Model config of the memory's `deep` members (repeatable), as for `lense recognize`.
    #[arg(long)]
    model: Vec<PathBuf>,
    /// Cache CNN embeddings in this folder.
    #[arg(long)]
    embedding_cache: Option<PathBuf>,
    /// Where to listen; port 0 takes a free port (the address is printed when ready).
    #[arg(long, default_value = serve::DEFAULT_ADDR)]
    addr: SocketAddr,
    /// The token every request must carry (`Authorization: Bearer TOKEN`); required to
    /// listen elsewhere than loopback. Default: `$LENSE_TOKEN`.
    #[arg(long)]
    token: Option<String>,
    /// The largest request body, bytes.
    #[arg(long, default_value_t = serve::DEFAULT_MAX_BODY)]
    max_body: usize,
    /// Recognitions at once [default: the number of CPUs].
    #[arg(long)]
    workers: Option<usize>,
    /// Seconds a change waits for another writer of the memory file (e.g. `lense teach`).
    #[arg(long, default_value_t = DEFAULT_LOCK_TIMEOUT.as_secs_f64())]
    lock_timeout: f64,
    /// Voxel leaf, metres, of the object views cut from a posted frame (0: every point); the
    /// leaf `lense scene` teaches with.
    #[arg(long, default_value_t = lense::scene::view::DEFAULT_VOXEL_M)]
    voxel: f32,
}

/// Runs `lense serve`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let lock_timeout = Duration::try_from_secs_f64(args.lock_timeout)
        .ok()
        .with_context(|| format!("--lock-timeout: {} is not a duration", args.lock_timeout))?;
    lense::scene::view::check_voxel(args.voxel).map_err(|e| anyhow::anyhow!("--voxel: {e}"))?;
    let workers = args.workers.unwrap_or_else(|| {
        std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get)
    });
    let config = Config {
        addr: args.addr,
        token: args
            .token
            .or_else(|| std::env::var(serve::TOKEN_VARIABLE).ok()),
        max_body: args.max_body,
    };
    let options = Options {
        memory: args.memory.clone(),
        context: Context::new(args.model, args.embedding_cache),
        lock_timeout,
        workers,
        voxel_m: args.voxel,
    };
    serve::run(config, options, |addr| {
        println!(
            "lense serve: listening on http://{addr}/ (memory {})",
            args.memory.display()
        );
    })?;
    Ok(())
}
