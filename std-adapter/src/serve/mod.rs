//! `lense serve`: the robot's recognition service and the teaching page (paper §3.2 and
//! "Robotic demonstrations": a person teaches the robot through a menu while it keeps
//! recognising; the robot's programs ask the recognition system over the network).
//!
//! One long-running process keeps the memory (and the CNN model of its deep members)
//! loaded and answers a versioned HTTP + JSON API (axum on tokio) on loopback by default:
//!
//! | route | does |
//! |---|---|
//! | `GET /v1/health` | `{"status":"ok",...}` |
//! | `GET /v1/memory` | categories with instance counts per member |
//! | `POST /v1/recognize` | body: one PCD or PLY object cloud → a recognition |
//! | `POST /v1/teach?label=NAME` | body: a cloud, or `&item=ID&object=I` of a recent item |
//! | `POST /v1/correct?label=NAME` | as teach, after a wrong answer |
//! | `POST /v1/scene` | body: a frame → segmented, every object recognised |
//! | `DELETE /v1/categories/NAME` | forgets a category |
//! | `POST /v1/categories/NAME/rename?to=NEW` | renames it |
//! | `GET /v1/recent` | recent items and the last questions and answers |
//! | `GET /v1/items/ID` | a recent item (view or frame) with its objects' answers |
//! | `POST /v1/items/ID/recognize` | asks about a recent item's objects again |
//! | `GET /v1/items/ID/preview.png` | an item's preview, objects outlined |
//! | `GET /v1/events` | server-sent events: `item`, `memory`, `history` |
//! | `GET /` | the teaching page (assets embedded in the binary) |
//!
//! A recognition has the fields of `lense recognize --json`
//! ([`crate::agent::RecognitionReport`]). Errors are 4xx/5xx with `{"error": "..."}` naming
//! the problem, and change nothing. Concurrency and durability: [`service`]. The API is
//! specified in `docs/openapi.yaml`.
//!
//! **Security.** No request names a path on the server: clouds come in the body, the memory
//! file is fixed at start. Bodies are bounded ([`Config::max_body`]) and clouds too
//! ([`service::MAX_VIEW_POINTS`]). Binding to an address other than loopback requires a
//! token, then checked on every request (`Authorization: Bearer T`, or `?token=T` for the
//! page and its event stream) in constant time.

pub mod bench;
mod page;
mod routes;
pub mod service;

pub use service::{Options, RequestError, Service};

use std::net::SocketAddr;
use std::sync::Arc;

/// The default address: loopback only.
pub const DEFAULT_ADDR: &str = "127.0.0.1:7878";
/// The default bound on a request body: 64 MiB (a 640 × 480 ASCII frame is ~20 MB).
pub const DEFAULT_MAX_BODY: usize = 64 << 20;
/// The environment variable the token may come from instead of `--token`.
pub const TOKEN_VARIABLE: &str = "LENSE_TOKEN";

/// How the service is reached.
#[derive(Debug)]
pub struct Config {
    /// Where to listen (port 0: any free port, printed when ready).
    pub addr: SocketAddr,
    /// The token every request must carry; required unless `addr` is loopback.
    pub token: Option<String>,
    /// The largest request body, bytes.
    pub max_body: usize,
}

/// Why the service did not start or stopped.
#[derive(Debug, thiserror::Error)]
pub enum ServeError {
    /// Binding elsewhere than loopback without a token.
    #[error(
        "{0} is not a loopback address: anyone who can reach it could change the memory; \
         give --token (or {TOKEN_VARIABLE}) to require a token on every request"
    )]
    NeedsToken(SocketAddr),
    /// An empty token would be no protection.
    #[error("the token is empty")]
    EmptyToken,
    /// The memory could not be loaded.
    #[error("{0}")]
    Memory(String),
    /// The socket or the runtime failed.
    #[error("{0}")]
    Io(#[from] std::io::Error),
}

/// Checks `config`, loads the memory, listens, calls `ready` with the bound address, and
/// serves until interrupted (SIGINT or SIGTERM). Every acknowledged change is on disk, so
/// stopping at any moment loses nothing acknowledged.
pub fn run(
    config: Config,
    options: Options,
    ready: impl FnOnce(SocketAddr),
) -> Result<(), ServeError> {
    if config.token.as_deref() == Some("") {
        return Err(ServeError::EmptyToken);
    }
    if config.token.is_none() && !config.addr.ip().is_loopback() {
        return Err(ServeError::NeedsToken(config.addr));
    }
    let workers = options.workers;
    let service = Service::new(options).map_err(|e| ServeError::Memory(e.message))?;
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(workers.clamp(1, 4))
        .enable_all()
        .build()?;
    runtime.block_on(async move {
        let listener = tokio::net::TcpListener::bind(config.addr).await?;
        ready(listener.local_addr()?);
        let app = routes::router(Arc::new(service), config.token, config.max_body);
        let mut terminate =
            tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate())?;
        tokio::select! {
            served = axum::serve(listener, app) => served?,
            _ = tokio::signal::ctrl_c() => {},
            _ = terminate.recv() => {},
        }
        Ok::<(), ServeError>(())
    })
}

/// Whether `given` equals `expected`, in time that depends only on their lengths (a
/// network client cannot find the token byte by byte from response times).
pub fn token_matches(given: &[u8], expected: &[u8]) -> bool {
    if given.len() != expected.len() {
        return false;
    }
    let diff = given
        .iter()
        .zip(expected)
        .fold(0u8, |acc, (a, b)| acc | (a ^ b));
    std::hint::black_box(diff) == 0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn token_comparison_needs_every_byte() {
        assert!(token_matches(b"s3cret", b"s3cret"));
        assert!(!token_matches(b"s3cres", b"s3cret"));
        assert!(!token_matches(b"t3cret", b"s3cret"));
        assert!(!token_matches(b"s3cre", b"s3cret"));
        assert!(!token_matches(b"", b"s3cret"));
    }

    #[test]
    fn a_public_address_needs_a_token() {
        let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
        let options = || Options {
            memory: dir.path().join("m.lense"),
            context: Default::default(),
            lock_timeout: std::time::Duration::from_secs(1),
            workers: 1,
            voxel_m: crate::scene::view::DEFAULT_VOXEL_M,
        };
        let config = |token: Option<&str>| Config {
            addr: "0.0.0.0:0".parse().unwrap_or_else(|e| panic!("{e}")),
            token: token.map(str::to_owned),
            max_body: 1024,
        };
        let refused = run(config(None), options(), |_| {});
        assert!(
            matches!(refused, Err(ServeError::NeedsToken(_))),
            "{refused:?}"
        );
        let refused = run(config(Some("")), options(), |_| {});
        assert!(
            matches!(refused, Err(ServeError::EmptyToken)),
            "{refused:?}"
        );
    }
}
