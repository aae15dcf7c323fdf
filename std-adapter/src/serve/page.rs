//! The teaching page at `/`: plain HTML, CSS and JavaScript embedded in the binary (no
//! framework, no CDN, works offline). It shows the latest view or frame with every object
//! outlined and named (unknown marked), lets a person pick an object (click or keyboard) and
//! type a label to teach or correct it, upload a view or frame, see the categories with their
//! instance counts and the last questions and answers, and forget a category after a
//! confirmation; it follows the service's server-sent events, so a frame a robot posts
//! appears at once.

use axum::http::header;
use axum::response::IntoResponse;

const INDEX: &str = include_str!("page/index.html");
const SCRIPT: &str = include_str!("page/app.js");
const STYLE: &str = include_str!("page/style.css");

pub(super) async fn index() -> impl IntoResponse {
    ([(header::CONTENT_TYPE, "text/html; charset=utf-8")], INDEX)
}

pub(super) async fn script() -> impl IntoResponse {
    (
        [(header::CONTENT_TYPE, "text/javascript; charset=utf-8")],
        SCRIPT,
    )
}

pub(super) async fn style() -> impl IntoResponse {
    ([(header::CONTENT_TYPE, "text/css; charset=utf-8")], STYLE)
}
