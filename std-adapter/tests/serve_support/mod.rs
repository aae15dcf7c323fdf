//! A `lense serve` process for the service's tests: started on an ephemeral loopback port,
//! asked over HTTP, killed when dropped; and the object views and frame the tests send.
#![allow(dead_code)] // each test file uses part of it

use lense::io::{PointCloud, pcd};
use lense_core::Point;
use std::io::{BufRead as _, BufReader, Read as _};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::Duration;

/// Set to make the service's checks expect a wrong answer: the proof that they can fail
/// (CI runs them so and expects a non-zero exit).
pub const FAIL_CHECK: &str = "LENSE_SERVE_FAIL_CHECK";

/// The label a check expects: `label`, or a wrong one under [`FAIL_CHECK`].
pub fn expected(label: &str) -> String {
    if std::env::var_os(FAIL_CHECK).is_some() {
        format!("{label}-fail-check")
    } else {
        label.to_owned()
    }
}

/// A running `lense serve`.
pub struct Server {
    child: Child,
    /// `http://127.0.0.1:PORT`.
    pub base: String,
    token: Option<String>,
    agent: ureq::Agent,
}

/// An HTTP answer: status and JSON body (`Null` when not JSON).
pub struct Answer {
    pub status: u16,
    pub json: serde_json::Value,
    pub bytes: Vec<u8>,
}

impl Server {
    /// Starts `lense serve --memory MEMORY --addr 127.0.0.1:0 EXTRA...` and waits (at most
    /// 60 s) until it listens.
    pub fn start(memory: &Path, extra: &[&str]) -> Server {
        let mut child = Command::new(env!("CARGO_BIN_EXE_lense"))
            .arg("serve")
            .arg("--memory")
            .arg(memory)
            .args(["--addr", "127.0.0.1:0"])
            .args(extra)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("lense serve starts");
        let stdout = child.stdout.take().expect("stdout piped");
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            for line in BufReader::new(stdout).lines() {
                let Ok(line) = line else { break };
                tx.send(line).ok();
            }
        });
        let line = match rx.recv_timeout(Duration::from_secs(60)) {
            Ok(line) => line,
            Err(_) => {
                child.kill().ok();
                let mut err = String::new();
                if let Some(mut e) = child.stderr.take() {
                    e.read_to_string(&mut err).ok();
                }
                panic!("lense serve did not start: {err}");
            }
        };
        let base = line
            .split_whitespace()
            .find_map(|w| w.strip_prefix("http://"))
            .map(|a| format!("http://{}", a.trim_end_matches('/')))
            .unwrap_or_else(|| panic!("no address in `{line}`"));
        let token = extra
            .iter()
            .position(|a| *a == "--token")
            .map(|i| extra[i + 1].to_owned());
        Server {
            child,
            base,
            token,
            agent: agent(),
        }
    }

    /// The process id.
    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    /// Kills the server with SIGKILL (no chance to clean up) and waits for it.
    pub fn kill9(&mut self) {
        self.child.kill().ok();
        self.child.wait().ok();
    }

    /// `METHOD path` with `body`, with the server's token when it has one.
    pub fn call(&self, method: &str, path: &str, body: Option<&[u8]>) -> Answer {
        call(
            &self.agent,
            &self.base,
            self.token.as_deref(),
            method,
            path,
            body,
        )
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        self.kill9();
    }
}

/// An HTTP client that returns 4xx/5xx answers instead of failing.
pub fn agent() -> ureq::Agent {
    ureq::Agent::config_builder()
        .http_status_as_error(false)
        .timeout_global(Some(Duration::from_secs(120)))
        .build()
        .into()
}

/// One request; `token` as `Authorization: Bearer`.
pub fn call(
    agent: &ureq::Agent,
    base: &str,
    token: Option<&str>,
    method: &str,
    path: &str,
    body: Option<&[u8]>,
) -> Answer {
    let url = format!("{base}{path}");
    let auth = token.map(|t| format!("Bearer {t}"));
    let response = match method {
        "GET" | "DELETE" => {
            let mut r = if method == "GET" {
                agent.get(&url)
            } else {
                agent.delete(&url)
            };
            if let Some(a) = &auth {
                r = r.header("Authorization", a);
            }
            r.call()
        }
        _ => {
            let mut r = agent.post(&url);
            if let Some(a) = &auth {
                r = r.header("Authorization", a);
            }
            match body {
                Some(b) => r.send(b),
                None => r.send_empty(),
            }
        }
    }
    .unwrap_or_else(|e| panic!("{method} {url}: {e}"));
    let status = response.status().as_u16();
    let mut bytes = Vec::new();
    response
        .into_body()
        .into_with_config()
        .limit(64 << 20)
        .reader()
        .read_to_end(&mut bytes)
        .expect("read the answer");
    let json = serde_json::from_slice(&bytes).unwrap_or(serde_json::Value::Null);
    Answer {
        status,
        json,
        bytes,
    }
}

/// The visible half of a cylinder of `radius` and `height` (metres), 0.8 m in front of the
/// sensor, sampled on a 120 × 20 grid (points closer than VFH's 6 mm normal radius), as a
/// binary PCD.
pub fn half_cylinder(radius: f32, height: f32) -> Vec<u8> {
    let mut points = Vec::new();
    for i in 0..120 {
        for j in 0..20 {
            let a = i as f32 * std::f32::consts::PI / 120.0;
            let z = j as f32 * height / 20.0;
            let mut p = Point::xyz(radius * a.cos(), height / 2.0 - z, 0.8 - radius * a.sin());
            (p.r, p.g, p.b) = (200, 60 + (radius * 1000.0) as u8, 40);
            points.push(p);
        }
    }
    pcd::to_bytes(&PointCloud::from_points(points), pcd::Encoding::Binary).expect("encode")
}

/// A can and a plate: two categories the handcrafted ensemble tells apart.
pub fn can(i: u32) -> Vec<u8> {
    half_cylinder(0.03 + 0.002 * i as f32, 0.12)
}

/// See [`can`].
pub fn plate(i: u32) -> Vec<u8> {
    half_cylinder(0.12 + 0.005 * i as f32, 0.015)
}

/// Two boxes on a table as an organized PCD frame (as `lense scene`'s tests use).
pub fn two_box_frame() -> Vec<u8> {
    use lense::scene::tabletop::{Block, render};
    let blocks = [
        Block {
            x: (-0.15, -0.03),
            z: (0.75, 0.87),
            bottom: 0.0,
            top: 0.10,
            label: 2,
        },
        Block {
            x: (0.03, 0.13),
            z: (0.70, 0.80),
            bottom: 0.0,
            top: 0.15,
            label: 3,
        },
    ];
    let (frame, _) = render(&blocks, 320, 240, 262.5);
    frame.to_pcd_bytes(None).expect("encode the frame")
}
