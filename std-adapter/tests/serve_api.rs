//! `lense serve` end to end over HTTP on an ephemeral loopback port: every route, its
//! errors (each changes nothing), the token, CLI teaches against a running server on the same
//! memory file, and a kill -9 during a burst of teaches.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a failed unwrap is a failed test

mod common;
mod serve_support;

use common::lense;
use serve_support::{Server, can, expected, plate, two_box_frame};
use std::collections::BTreeSet;
use std::path::Path;
use std::sync::{Arc, Mutex};

/// The category names of `GET /v1/memory`.
fn categories(server: &Server) -> BTreeSet<String> {
    let m = server.call("GET", "/v1/memory", None);
    assert_eq!(m.status, 200, "{}", m.json);
    m.json["categories"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["name"].as_str().unwrap().to_owned())
        .collect()
}

/// A request that must fail: method, path, body, the status and a word of the message.
type BadRequest = (&'static str, String, Option<Vec<u8>>, u16, &'static str);

#[test]
fn every_route_answers_and_every_error_changes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let memory = dir.path().join("robot.lense");
    let server = Server::start(&memory, &[]);

    let health = server.call("GET", "/v1/health", None);
    assert_eq!(
        (health.status, health.json["status"].as_str()),
        (200, Some("ok"))
    );

    // A memory that does not exist yet: no categories, every view unknown.
    let m = server.call("GET", "/v1/memory", None);
    assert_eq!(m.status, 200);
    assert_eq!(m.json["categories"].as_array().unwrap().len(), 0);
    let r = server.call("POST", "/v1/recognize", Some(&can(1)));
    assert_eq!(r.status, 200, "{}", r.json);
    assert!(r.json["label"].is_null(), "{}", r.json);
    assert!(!memory.exists());
    // Forgetting or renaming in an empty memory names the problem.
    let f = server.call("DELETE", "/v1/categories/can", None);
    assert_eq!(f.status, 404, "{}", f.json);

    // Teach two categories (each 200 only once saved).
    for i in 0..3 {
        let t = server.call("POST", "/v1/teach?label=can", Some(&can(i)));
        assert_eq!(t.status, 200, "{}", t.json);
        assert_eq!(t.json["done"], "taught");
        assert_eq!(t.json["instances"], 4);
        let t = server.call("POST", "/v1/teach?label=plate", Some(&plate(i)));
        assert_eq!(t.status, 200, "{}", t.json);
    }
    assert!(memory.exists());
    let m = server.call("GET", "/v1/memory", None);
    assert_eq!(m.json["memory"], "robot.lense");
    let members: Vec<&str> = m.json["members"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x["member"].as_str().unwrap())
        .collect();
    assert_eq!(members, ["good", "esf", "vfh", "grsd"]);
    assert_eq!(m.json["categories"][0]["name"], "can");
    assert_eq!(
        m.json["categories"][0]["instances"],
        serde_json::json!([3, 3, 3, 3])
    );

    // Recognition: the shape of `lense recognize --json`.
    let r = server.call("POST", "/v1/recognize", Some(&can(1)));
    assert_eq!(r.status, 200, "{}", r.json);
    assert_eq!(r.json["label"], expected("can").as_str(), "{}", r.json);
    assert_eq!(r.json["members"].as_array().unwrap().len(), 4);
    assert!(r.json["members"][0]["distance"].as_f64().unwrap() >= 0.0);
    assert!(r.json["votes"].as_u64().unwrap() >= 3);
    let view_item = r.json["item"].as_u64().unwrap();
    let cli = lense(&[
        "recognize",
        "--json",
        "--memory",
        memory.to_str().unwrap(),
        &write(dir.path(), "can1.pcd", &can(1)),
    ]);
    assert!(cli.0, "{}", cli.1);
    let cli: serde_json::Value = serde_json::from_str(cli.1.lines().next().unwrap()).unwrap();
    for field in ["label", "votes", "distance", "members"] {
        assert_eq!(
            cli[field], r.json[field],
            "{field}: CLI {cli} vs service {}",
            r.json
        );
    }

    // Every error: 4xx, a JSON message naming the problem, the file unchanged.
    let before = std::fs::read(&memory).unwrap();
    let tiny = lense::io::pcd::to_bytes(
        &lense::io::PointCloud::from_points(vec![lense_core::Point::xyz(0.0, 0.0, 0.8); 3]),
        lense::io::pcd::Encoding::Ascii,
    )
    .unwrap();
    let errors: Vec<BadRequest> = vec![
        (
            "POST",
            "/v1/teach?label=unknown".into(),
            Some(can(1)),
            400,
            "unknown",
        ),
        (
            "POST",
            "/v1/teach?label=a%0Ab".into(),
            Some(can(1)),
            400,
            "control character",
        ),
        (
            "POST",
            "/v1/teach?label=%20pad".into(),
            Some(can(1)),
            400,
            "white space",
        ),
        ("POST", "/v1/teach".into(), Some(can(1)), 400, "label"),
        (
            "POST",
            "/v1/teach?label=can".into(),
            None,
            400,
            "body is empty",
        ),
        (
            "POST",
            "/v1/teach?label=can".into(),
            Some(b"VERSION .7\ngarbage".to_vec()),
            400,
            "request-body.pcd",
        ),
        (
            "POST",
            "/v1/teach?label=can".into(),
            Some(tiny.clone()),
            422,
            "points",
        ),
        (
            "POST",
            "/v1/recognize".into(),
            Some(b"ply\nformat nonsense\n".to_vec()),
            400,
            "request-body.ply",
        ),
        (
            "POST",
            "/v1/teach?label=can&item=999".into(),
            None,
            404,
            "no recent item 999",
        ),
        (
            "POST",
            format!("/v1/teach?label=can&item={view_item}&object=5"),
            None,
            400,
            "objects 1..=1",
        ),
        (
            "POST",
            format!("/v1/teach?label=can&item={view_item}"),
            Some(can(1)),
            400,
            "not both",
        ),
        (
            "DELETE",
            "/v1/categories/nothing".into(),
            None,
            404,
            "no category `nothing`",
        ),
        (
            "POST",
            "/v1/categories/can/rename?to=plate".into(),
            None,
            409,
            "exists already",
        ),
        (
            "POST",
            "/v1/categories/can/rename?to=unknown".into(),
            None,
            400,
            "unknown",
        ),
        (
            "POST",
            "/v1/categories/cup/rename?to=mug".into(),
            None,
            404,
            "no category `cup`",
        ),
        ("POST", "/v1/categories/can/rename".into(), None, 400, "to"),
        ("GET", "/v1/items/abc/preview.png".into(), None, 400, "path"),
        (
            "GET",
            "/v1/no-such-route".into(),
            None,
            404,
            "no route GET /v1/no-such-route",
        ),
        (
            "POST",
            "/v1/scene".into(),
            Some(b"not a frame".to_vec()),
            400,
            "request-body.pcd",
        ),
    ];
    for (method, path, body, status, names) in &errors {
        let a = server.call(method, path, body.as_deref());
        assert_eq!(a.status, *status, "{method} {path}: {}", a.json);
        let message = a.json["error"]
            .as_str()
            .unwrap_or_else(|| panic!("{method} {path}: {}", a.json));
        assert!(
            message.contains(names),
            "{method} {path}: `{message}` should name `{names}`"
        );
    }
    assert_eq!(
        std::fs::read(&memory).unwrap(),
        before,
        "an error changed the memory"
    );
    assert_eq!(
        categories(&server),
        ["can", "plate"].map(String::from).into()
    );

    // Teach and correct by reference to the recent view.
    let t = server.call(
        "POST",
        &format!("/v1/teach?label=can&item={view_item}&object=1"),
        None,
    );
    assert_eq!(t.status, 200, "{}", t.json);
    let c = server.call(
        "POST",
        &format!("/v1/correct?label=tin&item={view_item}"),
        None,
    );
    assert_eq!(
        (c.status, c.json["done"].as_str()),
        (200, Some("corrected")),
        "{}",
        c.json
    );
    assert_eq!(
        categories(&server),
        ["can", "plate", "tin"].map(String::from).into()
    );

    // A frame: segmented, each object recognised, a preview, teachable by index.
    let s = server.call("POST", "/v1/scene", Some(&two_box_frame()));
    assert_eq!(s.status, 200, "{}", s.json);
    assert_eq!(s.json["kind"], "frame");
    let objects = s.json["objects"].as_array().unwrap();
    assert_eq!(objects.len(), 2, "{}", s.json);
    assert!(
        objects[0]["recognition"]["members"]
            .as_array()
            .unwrap()
            .len()
            == 4
    );
    let frame = s.json["id"].as_u64().unwrap();
    let png = server.call("GET", &format!("/v1/items/{frame}/preview.png"), None);
    assert_eq!(png.status, 200);
    assert!(png.bytes.starts_with(b"\x89PNG"));
    let t = server.call(
        "POST",
        &format!("/v1/teach?label=box&item={frame}&object=2"),
        None,
    );
    assert_eq!(t.status, 200, "{}", t.json);
    let again = server.call("POST", "/v1/scene", Some(&two_box_frame()));
    assert_eq!(
        again.json["objects"][1]["recognition"]["label"],
        expected("box").as_str()
    );
    let recent = server.call("GET", "/v1/recent", None);
    assert_eq!(recent.json["items"][0]["id"], again.json["id"]);
    assert!(
        recent.json["history"][0]["question"]
            .as_str()
            .unwrap()
            .starts_with("scene")
    );

    // Rename, then forget.
    let r = server.call("POST", "/v1/categories/tin/rename?to=mug", None);
    assert_eq!(r.status, 200, "{}", r.json);
    let f = server.call("DELETE", "/v1/categories/mug", None);
    assert_eq!(
        (f.status, f.json["instances"].as_u64()),
        (200, Some(4)),
        "{}",
        f.json
    );
    assert_eq!(
        categories(&server),
        ["box", "can", "plate"].map(String::from).into()
    );

    // The page and its assets are served from the binary.
    let page = server.call("GET", "/", None);
    assert_eq!(page.status, 200);
    assert!(String::from_utf8_lossy(&page.bytes).contains("teach the robot"));
    assert_eq!(server.call("GET", "/app.js", None).status, 200);
    assert_eq!(server.call("GET", "/style.css", None).status, 200);
}

#[test]
fn a_change_is_announced_to_event_stream_subscribers() {
    use std::io::BufRead as _;
    let dir = tempfile::tempdir().unwrap();
    let server = Server::start(&dir.path().join("m.lense"), &[]);
    let response = serve_support::agent()
        .get(&format!("{}/v1/events", server.base))
        .call()
        .unwrap();
    assert_eq!(response.status().as_u16(), 200);
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let reader = std::io::BufReader::new(response.into_body().into_reader());
        for line in reader.lines() {
            let Ok(line) = line else { break };
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    // Subscribed once the response has started; then teach.
    let t = server.call("POST", "/v1/teach?label=can", Some(&can(0)));
    assert_eq!(t.status, 200);
    let mut seen = Vec::new();
    while let Ok(line) = rx.recv_timeout(std::time::Duration::from_secs(10)) {
        if line.starts_with("data:") {
            seen.push(line);
        }
        if seen.iter().any(|l| l.contains("\"memory\"")) {
            return;
        }
    }
    panic!("no memory event after a teach; saw {seen:?}");
}

#[test]
fn bodies_are_bounded_and_a_token_is_checked_on_every_request() {
    let dir = tempfile::tempdir().unwrap();
    let memory = dir.path().join("m.lense");
    let server = Server::start(&memory, &["--max-body", "100000", "--token", "s3cret"]);
    let agent = serve_support::agent();
    let call = |token: Option<&str>, method: &str, path: &str| {
        serve_support::call(&agent, &server.base, token, method, path, None).status
    };
    for path in ["/", "/v1/health", "/v1/memory", "/v1/events", "/v1/recent"] {
        assert_eq!(call(None, "GET", path), 401, "{path} without the token");
        assert_eq!(
            call(Some("s3cres"), "GET", path),
            401,
            "{path} with a wrong token"
        );
    }
    assert_eq!(call(None, "POST", "/v1/teach?label=x"), 401);
    assert_eq!(call(None, "DELETE", "/v1/categories/x"), 401);
    assert_eq!(call(Some("s3cret"), "GET", "/v1/health"), 200);
    assert_eq!(call(None, "GET", "/v1/health?token=s3cret"), 200);
    let a = serve_support::call(&agent, &server.base, None, "GET", "/v1/memory", None);
    assert!(
        a.json["error"].as_str().unwrap().contains("needs a token"),
        "{}",
        a.json
    );

    // A body over --max-body: 413 naming the limit; nothing stored.
    let big = vec![b'x'; 200_000];
    let a = server.call("POST", "/v1/teach?label=can", Some(&big));
    assert_eq!(a.status, 413, "{}", a.json);
    assert!(
        a.json["error"].as_str().unwrap().contains("100000 bytes"),
        "{}",
        a.json
    );
    assert!(!memory.exists());

    // Listening beyond loopback without a token is refused at start.
    let (ok, out) = lense(&[
        "serve",
        "--memory",
        memory.to_str().unwrap(),
        "--addr",
        "0.0.0.0:0",
    ]);
    assert!(
        !ok && out.contains("not a loopback address") && out.contains("--token"),
        "{out}"
    );
}

#[test]
fn a_cloud_over_the_point_limit_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let memory = dir.path().join("m.lense");
    let server = Server::start(&memory, &[]);
    let n = lense::serve::service::MAX_VIEW_POINTS + 1;
    let points: Vec<lense_core::Point> = (0..n)
        .map(|i| lense_core::Point::xyz((i % 1000) as f32 * 1e-4, (i / 1000) as f32 * 1e-4, 0.8))
        .collect();
    let body = lense::io::pcd::to_bytes(
        &lense::io::PointCloud::from_points(points),
        lense::io::pcd::Encoding::Binary,
    )
    .unwrap();
    let a = server.call("POST", "/v1/teach?label=sheet", Some(&body));
    assert_eq!(a.status, 413, "{}", a.json);
    assert!(
        a.json["error"].as_str().unwrap().contains("points, above"),
        "{}",
        a.json
    );
    assert!(!memory.exists());
}

/// Writes `bytes` to `dir/name`; returns the path as text.
fn write(dir: &Path, name: &str, bytes: &[u8]) -> String {
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    path.to_string_lossy().into_owned()
}

#[test]
fn cli_teaches_and_service_teaches_on_one_file_lose_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let memory = dir.path().join("shared.lense");
    let m = memory.to_str().unwrap().to_owned();
    // The CLI creates the memory; the service starts on it.
    let first = write(dir.path(), "can0.pcd", &can(0));
    let (ok, out) = lense(&["teach", "--memory", &m, "--label", "cli0", &first]);
    assert!(ok, "{out}");
    let server = Server::start(&memory, &[]);
    const ROUNDS: u32 = 6;
    let views: Vec<String> = (0..ROUNDS)
        .map(|i| write(dir.path(), &format!("plate{i}.pcd"), &plate(i)))
        .collect();
    std::thread::scope(|s| {
        s.spawn(|| {
            for (i, view) in views.iter().enumerate() {
                let label = format!("cli{}", i + 1);
                let (ok, out) = lense(&["teach", "--memory", &m, "--label", &label, view]);
                assert!(ok, "{out}");
            }
        });
        s.spawn(|| {
            for i in 0..ROUNDS {
                let a = server.call("POST", &format!("/v1/teach?label=srv{i}"), Some(&can(i)));
                assert_eq!(a.status, 200, "{}", a.json);
            }
        });
    });
    let mut want: BTreeSet<String> = (0..=ROUNDS).map(|i| format!("cli{i}")).collect();
    want.extend((0..ROUNDS).map(|i| format!("srv{i}")));
    // The service sees the CLI's teaches, and the file has every one of both.
    assert_eq!(categories(&server), want);
    let (ok, shown) = lense(&["memory", "show", &m]);
    assert!(ok, "{shown}");
    for label in &want {
        assert!(
            shown.lines().any(|l| l.starts_with(&format!("{label} "))),
            "{label} lost:\n{shown}"
        );
    }
    // A recognition after a CLI teach answers from the updated file.
    let (ok, out) = lense(&["teach", "--memory", &m, "--label", "late", &first]);
    assert!(ok, "{out}");
    assert!(categories(&server).contains("late"));
}

#[test]
fn kill_9_during_a_burst_of_teaches_loses_no_acknowledged_teach() {
    let dir = tempfile::tempdir().unwrap();
    let memory = dir.path().join("burst.lense");
    let mut server = Server::start(&memory, &[]);
    let base = server.base.clone();
    let acknowledged = Arc::new(Mutex::new(Vec::<String>::new()));
    let clients: Vec<_> = (0..4)
        .map(|c| {
            let (base, acknowledged) = (base.clone(), Arc::clone(&acknowledged));
            std::thread::spawn(move || {
                let agent = serve_support::agent();
                for i in 0.. {
                    let label = format!("c{c}n{i}");
                    let body = if i % 2 == 0 { can(i % 5) } else { plate(i % 5) };
                    let url = format!("{base}/v1/teach?label={label}");
                    match agent.post(&url).send(&body[..]) {
                        Ok(r) if r.status() == 200 => acknowledged.lock().unwrap().push(label),
                        Ok(r) => panic!("{label}: status {}", r.status()),
                        // The server was killed.
                        Err(_) => return,
                    }
                }
            })
        })
        .collect();
    let started = std::time::Instant::now();
    while acknowledged.lock().unwrap().len() < 12 {
        assert!(started.elapsed().as_secs() < 120, "teaches too slow");
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    server.kill9();
    for c in clients {
        c.join().unwrap();
    }
    let acknowledged = acknowledged.lock().unwrap().clone();
    // The file is valid, has every acknowledged teach, and a restarted service serves it.
    let (ok, shown) = lense(&["memory", "show", memory.to_str().unwrap()]);
    assert!(ok, "{shown}");
    let server = Server::start(&memory, &[]);
    let known = categories(&server);
    for label in &acknowledged {
        assert!(
            known.contains(label),
            "acknowledged `{label}` lost; memory has {known:?}"
        );
    }
    // And the restarted service takes changes again.
    let a = server.call("POST", "/v1/teach?label=after", Some(&can(0)));
    assert_eq!(a.status, 200, "{}", a.json);
}
