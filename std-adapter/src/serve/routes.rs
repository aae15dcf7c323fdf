//! The HTTP side of the service: routes, the token check, body bounds, and errors as JSON.
//! Each route parses its request and calls one [`Service`] method on a blocking thread
//! (describing a view is CPU work), so the event loop keeps serving meanwhile.

use std::convert::Infallible;
use std::sync::Arc;

use axum::{
    Json, Router,
    body::{Body, Bytes},
    extract::{
        DefaultBodyLimit, Path, Query, State,
        rejection::{BytesRejection, PathRejection, QueryRejection},
    },
    http::{HeaderValue, Request, StatusCode, header},
    middleware::{self, Next},
    response::{
        IntoResponse, Response,
        sse::{Event, KeepAlive, Sse},
    },
    routing::{delete, get, post},
};
use futures_util::Stream;
use serde::Deserialize;

use super::service::{Lesson, RequestError, Service};
use super::{page, token_matches};

/// What every route can reach.
struct App {
    service: Arc<Service>,
    token: Option<String>,
    max_body: usize,
}

type Shared = State<Arc<App>>;

/// The service's routes behind the token check and the body bound.
pub(super) fn router(service: Arc<Service>, token: Option<String>, max_body: usize) -> Router {
    let app = Arc::new(App {
        service,
        token,
        max_body,
    });
    Router::new()
        .route("/", get(page::index))
        .route("/app.js", get(page::script))
        .route("/style.css", get(page::style))
        .route("/v1/health", get(health))
        .route("/v1/memory", get(memory))
        .route("/v1/recognize", post(recognize))
        .route("/v1/teach", post(teach))
        .route("/v1/correct", post(correct))
        .route("/v1/scene", post(scene))
        .route("/v1/categories/{name}", delete(forget))
        .route("/v1/categories/{name}/rename", post(rename))
        .route("/v1/recent", get(recent))
        .route("/v1/items/{id}", get(item))
        .route("/v1/items/{id}/recognize", post(reask))
        .route("/v1/items/{id}/preview.png", get(preview))
        .route("/v1/events", get(events))
        .fallback(not_found)
        .layer(DefaultBodyLimit::max(max_body))
        .layer(middleware::from_fn_with_state(Arc::clone(&app), authorise))
        .with_state(app)
}

impl IntoResponse for RequestError {
    fn into_response(self) -> Response {
        let status = StatusCode::from_u16(self.status).unwrap_or(StatusCode::INTERNAL_SERVER_ERROR);
        (status, Json(serde_json::json!({ "error": self.message }))).into_response()
    }
}

/// Runs `f` on a blocking thread; a panic there is a 500, not a dead service.
async fn blocking<T: Send + 'static>(
    f: impl FnOnce() -> Result<T, RequestError> + Send + 'static,
) -> Result<T, RequestError> {
    tokio::task::spawn_blocking(f)
        .await
        .map_err(|e| RequestError::with(500, format!("the request's worker failed: {e}")))?
}

/// Refuses a request without the right token (when the service has one).
async fn authorise(State(app): Shared, request: Request<Body>, next: Next) -> Response {
    let Some(expected) = &app.token else {
        return next.run(request).await;
    };
    let bearer = request
        .headers()
        .get(header::AUTHORIZATION)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.strip_prefix("Bearer "));
    let query = request
        .uri()
        .query()
        .and_then(|q| q.split('&').find_map(|kv| kv.strip_prefix("token=")));
    match bearer.or(query) {
        Some(given) if token_matches(given.as_bytes(), expected.as_bytes()) => {
            next.run(request).await
        }
        given => {
            let mut response = RequestError::with(
                401,
                if given.is_some() {
                    "wrong token"
                } else {
                    "this service needs a token: send `Authorization: Bearer TOKEN` \
                     (or `?token=TOKEN`)"
                },
            )
            .into_response();
            response
                .headers_mut()
                .insert(header::WWW_AUTHENTICATE, HeaderValue::from_static("Bearer"));
            response
        }
    }
}

/// The body, or 413 above the bound / 400 when it could not be read.
fn body(app: &App, body: Result<Bytes, BytesRejection>) -> Result<Bytes, RequestError> {
    body.map_err(|r| {
        if r.status() == StatusCode::PAYLOAD_TOO_LARGE {
            RequestError::with(
                413,
                format!(
                    "the request body is larger than the service's limit of {} bytes \
                     (lense serve --max-body)",
                    app.max_body
                ),
            )
        } else {
            RequestError::bad(r.body_text())
        }
    })
}

fn query<T>(q: Result<Query<T>, QueryRejection>) -> Result<T, RequestError> {
    q.map(|Query(q)| q)
        .map_err(|r| RequestError::bad(format!("query: {}", r.body_text())))
}

fn path<T>(p: Result<Path<T>, PathRejection>) -> Result<T, RequestError> {
    p.map(|Path(p)| p)
        .map_err(|r| RequestError::bad(format!("path: {}", r.body_text())))
}

async fn health(State(app): Shared) -> Json<serde_json::Value> {
    Json(serde_json::json!({
        "status": "ok",
        "service": "lense",
        "version": env!("CARGO_PKG_VERSION"),
        "api": 1,
        "memory_version": app.service.version(),
    }))
}

async fn memory(State(app): Shared) -> Result<Response, RequestError> {
    let service = Arc::clone(&app.service);
    Ok(Json(blocking(move || service.memory()).await?).into_response())
}

async fn recognize(
    State(app): Shared,
    bytes: Result<Bytes, BytesRejection>,
) -> Result<Response, RequestError> {
    let bytes = body(&app, bytes)?;
    let service = Arc::clone(&app.service);
    Ok(Json(blocking(move || service.recognize(&bytes)).await?).into_response())
}

async fn scene(
    State(app): Shared,
    bytes: Result<Bytes, BytesRejection>,
) -> Result<Response, RequestError> {
    let bytes = body(&app, bytes)?;
    let service = Arc::clone(&app.service);
    Ok(Json(blocking(move || service.scene(&bytes)).await?).into_response())
}

/// `?label=NAME[&item=ID[&object=I]]`.
#[derive(Debug, Deserialize)]
struct LessonQuery {
    label: String,
    item: Option<u64>,
    object: Option<usize>,
}

async fn lesson(
    app: Arc<App>,
    q: Result<Query<LessonQuery>, QueryRejection>,
    bytes: Result<Bytes, BytesRejection>,
    corrected: bool,
) -> Result<Response, RequestError> {
    let q = query(q)?;
    let bytes = body(&app, bytes)?;
    let service = Arc::clone(&app.service);
    let report = blocking(move || {
        let lesson = match (q.item, q.object, bytes.is_empty()) {
            (Some(item), object, true) => Lesson::Object {
                item,
                object: object.unwrap_or(1),
            },
            (None, None, false) => Lesson::Body(&bytes),
            (Some(_), _, false) => {
                return Err(RequestError::bad(
                    "give either a cloud in the body or `item` (and `object`), not both",
                ));
            }
            (None, Some(_), _) => {
                return Err(RequestError::bad(
                    "`object` needs `item`, the recent item's id",
                ));
            }
            (None, None, true) => {
                return Err(RequestError::bad(
                    "the request body is empty: send one PCD or PLY object cloud, or give \
                     `item` and `object` of a recent view or frame",
                ));
            }
        };
        service.teach(&q.label, lesson, corrected)
    })
    .await?;
    Ok(Json(report).into_response())
}

async fn teach(
    State(app): Shared,
    q: Result<Query<LessonQuery>, QueryRejection>,
    bytes: Result<Bytes, BytesRejection>,
) -> Result<Response, RequestError> {
    lesson(app, q, bytes, false).await
}

async fn correct(
    State(app): Shared,
    q: Result<Query<LessonQuery>, QueryRejection>,
    bytes: Result<Bytes, BytesRejection>,
) -> Result<Response, RequestError> {
    lesson(app, q, bytes, true).await
}

async fn forget(
    State(app): Shared,
    name: Result<Path<String>, PathRejection>,
) -> Result<Response, RequestError> {
    let name = path(name)?;
    let service = Arc::clone(&app.service);
    Ok(Json(blocking(move || service.forget(&name)).await?).into_response())
}

/// `?to=NEW`.
#[derive(Debug, Deserialize)]
struct RenameQuery {
    to: String,
}

async fn rename(
    State(app): Shared,
    name: Result<Path<String>, PathRejection>,
    q: Result<Query<RenameQuery>, QueryRejection>,
) -> Result<Response, RequestError> {
    let name = path(name)?;
    let to = query(q)?.to;
    let service = Arc::clone(&app.service);
    Ok(Json(blocking(move || service.rename(&name, &to)).await?).into_response())
}

async fn recent(State(app): Shared) -> Json<super::service::RecentSummary> {
    Json(app.service.recent())
}

async fn item(
    State(app): Shared,
    id: Result<Path<u64>, PathRejection>,
) -> Result<Response, RequestError> {
    Ok(Json(app.service.item(path(id)?)?).into_response())
}

async fn reask(
    State(app): Shared,
    id: Result<Path<u64>, PathRejection>,
) -> Result<Response, RequestError> {
    let id = path(id)?;
    let service = Arc::clone(&app.service);
    Ok(Json(blocking(move || service.reask(id)).await?).into_response())
}

async fn preview(
    State(app): Shared,
    id: Result<Path<u64>, PathRejection>,
) -> Result<Response, RequestError> {
    let png = app.service.preview(path(id)?)?;
    Ok((
        [
            (header::CONTENT_TYPE, "image/png"),
            (header::CACHE_CONTROL, "no-store"),
        ],
        png.as_ref().clone(),
    )
        .into_response())
}

async fn events(State(app): Shared) -> Sse<impl Stream<Item = Result<Event, Infallible>>> {
    use tokio::sync::broadcast::error::RecvError;
    let stream = futures_util::stream::unfold(app.service.subscribe(), |mut rx| async move {
        let data = match rx.recv().await {
            Ok(data) => data,
            // Missed events: the page reloads everything on `memory`.
            Err(RecvError::Lagged(_)) => r#"{"event":"memory"}"#.to_owned(),
            Err(RecvError::Closed) => return None,
        };
        Some((Ok(Event::default().data(data)), rx))
    });
    Sse::new(stream).keep_alive(KeepAlive::default())
}

async fn not_found(request: Request<Body>) -> RequestError {
    RequestError::not_found(format!(
        "no route {} {} (the API is under /v1/, see docs/openapi.yaml)",
        request.method(),
        request.uri().path()
    ))
}
