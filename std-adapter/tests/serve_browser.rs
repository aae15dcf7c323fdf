//! The teaching page in a real headless browser: Debian's `chromium` driven by
//! `chromedriver` over WebDriver (fantoccini). A person uploads a view, sees the wrong
//! answer, picks the object, types its category and corrects it, and sees the answer change;
//! a frame the robot posts appears by itself (server-sent events); a category is forgotten
//! after the confirmation. The screenshot the README shows (`docs/serve.png`) is taken here.
//!
//! Ignored in the plain suite (needs `chromium` and `chromium-driver`); CI runs it.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a failed unwrap is a failed test

mod serve_support;

use fantoccini::{ClientBuilder, Locator};
use serve_support::{Server, can, expected, plate, two_box_frame};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// A running chromedriver, killed when dropped.
struct Driver(Child, u16);

impl Drop for Driver {
    fn drop(&mut self) {
        self.0.kill().ok();
        self.0.wait().ok();
    }
}

fn start_driver() -> Driver {
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let child = Command::new(std::env::var("CHROMEDRIVER").unwrap_or("chromedriver".into()))
        .arg(format!("--port={port}"))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("chromedriver starts (apt-get install chromium chromium-driver)");
    let driver = Driver(child, port);
    let started = Instant::now();
    while std::net::TcpStream::connect(("127.0.0.1", port)).is_err() {
        assert!(
            started.elapsed() < Duration::from_secs(30),
            "chromedriver not listening"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
    driver
}

/// Waits (at most 60 s) until the text of `css` contains `want`; returns it.
async fn wait_for_text(client: &fantoccini::Client, css: &str, want: &str) -> String {
    let started = Instant::now();
    let mut last = String::new();
    while started.elapsed() < Duration::from_secs(60) {
        if let Ok(e) = client.find(Locator::Css(css)).await {
            last = e.text().await.unwrap_or_default();
            if last.contains(want) {
                return last;
            }
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    let mut shown = Vec::new();
    for id in ["error", "history", "selected"] {
        if let Ok(e) = client.find(Locator::Id(id)).await {
            shown.push(format!("{id}: `{}`", e.text().await.unwrap_or_default()));
        }
    }
    panic!(
        "`{css}` never showed `{want}`: last `{last}`; page {}",
        shown.join("; ")
    );
}

#[test]
#[ignore = "needs chromium and chromium-driver (CI installs them)"]
fn a_person_teaches_through_the_page_in_a_real_browser() {
    let dir = tempfile::tempdir().unwrap();
    let memory = dir.path().join("robot.lense");
    let server = Server::start(&memory, &[]);
    // The robot already knows a plate (one view: one correction outweighs it, k = 3).
    let taught = server.call("POST", "/v1/teach?label=plate", Some(&plate(0)));
    assert_eq!(taught.status, 200, "{}", taught.json);
    let view = dir.path().join("can.pcd");
    std::fs::write(&view, can(2)).unwrap();
    let profile = tempfile::tempdir().unwrap();
    let driver = start_driver();

    let runtime = tokio::runtime::Runtime::new().unwrap();
    runtime.block_on(async {
        let mut caps = serde_json::Map::new();
        caps.insert("browserName".into(), "chrome".into());
        caps.insert(
            "goog:chromeOptions".into(),
            serde_json::json!({
                "binary": std::env::var("CHROMIUM").unwrap_or("/usr/bin/chromium".into()),
                "args": [
                    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                    "--no-first-run", "--disable-background-networking",
                    "--disable-component-update", "--disable-sync",
                    format!("--user-data-dir={}", profile.path().display()),
                    "--window-size=1280,900",
                ],
            }),
        );
        let client = ClientBuilder::new(hyper_util::client::legacy::connect::HttpConnector::new())
            .capabilities(caps)
            .connect(&format!("http://127.0.0.1:{}", driver.1))
            .await
            .expect("a chromium session");
        client.goto(&format!("{}/", server.base)).await.unwrap();
        wait_for_text(&client, "#categories tbody", "plate").await;

        // Upload the can: the robot, knowing only plates, says plate.
        let file = client.find(Locator::Id("file")).await.unwrap();
        file.send_keys(view.to_str().unwrap()).await.unwrap();
        client
            .find(Locator::Id("send"))
            .await
            .unwrap()
            .click()
            .await
            .unwrap();
        wait_for_text(&client, ".object span", "plate").await;
        wait_for_text(&client, "#answer-text", "plate").await;

        // Pick the object by clicking it, type the right name, correct.
        client
            .find(Locator::Css(".object"))
            .await
            .unwrap()
            .click()
            .await
            .unwrap();
        let label = client.find(Locator::Id("label")).await.unwrap();
        label.send_keys("can").await.unwrap();
        client
            .find(Locator::Id("correct"))
            .await
            .unwrap()
            .click()
            .await
            .unwrap();
        // The page asks again: the answer has changed.
        let want = expected("can");
        wait_for_text(&client, ".object span", &want).await;
        wait_for_text(&client, "#answer-text", &want).await;
        wait_for_text(&client, "#categories tbody", "can").await;
        wait_for_text(
            &client,
            "#history",
            "correct object 1 of item 1 as `can` → stored",
        )
        .await;

        // The robot posts a frame: the page shows it by itself.
        let posted = server.call("POST", "/v1/scene", Some(&two_box_frame()));
        assert_eq!(posted.status, 200, "{}", posted.json);
        wait_for_text(&client, "#item-caption", "2 object(s)").await;
        // Keyboard: Tab to the second object, Enter picks it, type, Enter teaches.
        let second = client
            .find(Locator::Css(".object[data-index='2']"))
            .await
            .unwrap();
        second.send_keys("\u{e007}").await.unwrap(); // Enter on the focused button
        let label = client.find(Locator::Id("label")).await.unwrap();
        label.send_keys("box\u{e007}").await.unwrap();
        wait_for_text(&client, ".object[data-index='2'] span", "box").await;

        let png = client.screenshot().await.unwrap();
        let shot = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/serve.png");
        std::fs::write(&shot, &png).unwrap();

        // Forget plate, after confirming.
        client
            .find(Locator::Css("button[aria-label='forget plate']"))
            .await
            .unwrap()
            .click()
            .await
            .unwrap();
        client.accept_alert().await.unwrap();
        let started = Instant::now();
        loop {
            let rows = client
                .find(Locator::Css("#categories tbody"))
                .await
                .unwrap();
            if !rows.text().await.unwrap().contains("plate") {
                break;
            }
            assert!(
                started.elapsed() < Duration::from_secs(30),
                "plate not forgotten"
            );
            tokio::time::sleep(Duration::from_millis(100)).await;
        }
        client.close().await.unwrap();
    });
    let m = server.call("GET", "/v1/memory", None);
    let names: Vec<&str> = m.json["categories"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["can", "box"], "{}", m.json);
}
