//! The monitor's web server (axum): the page, its live updates as
//! server-sent events, the same snapshot as JSON, `/metrics`, and the frames
//! only when they are on.
//!
//! | path | what |
//! | --- | --- |
//! | `/` , `/app.js`, `/style.css` | the page, embedded in the binary |
//! | `/events` | a [`Snapshot`] as JSON every [`PUSH_EVERY`], the first at once (server-sent events) |
//! | `/api/fleet` | the snapshot now, JSON |
//! | `/metrics` | the Prometheus text format |
//! | `/frames/{site}/{robot}` | the robot's newest grayscale frame (PNG): 404 unless `--frames` |

use crate::metrics;
use crate::view::{FleetView, Snapshot};
use axum::extract::{Path, State};
use axum::http::{header, StatusCode};
use axum::response::sse::{Event, KeepAlive, Sse};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use axum::{Json, Router};
use futures_util::stream::Stream;
use hri_common::fleet::RobotId;
use std::convert::Infallible;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// How often the page gets a new snapshot.
pub const PUSH_EVERY: Duration = Duration::from_millis(1000);

const INDEX_HTML: &str = include_str!("page/index.html");
const APP_JS: &str = include_str!("page/app.js");
const STYLE_CSS: &str = include_str!("page/style.css");

type Shared = Arc<Mutex<FleetView>>;

fn snapshot(view: &Shared) -> Snapshot {
    view.lock().expect("view lock").snapshot(Instant::now())
}

/// The server's routes over `view`.
pub fn router(view: Shared) -> Router {
    Router::new()
        .route("/", get(|| async { ([(header::CONTENT_TYPE, "text/html; charset=utf-8")], INDEX_HTML) }))
        .route("/app.js", get(|| async { ([(header::CONTENT_TYPE, "text/javascript; charset=utf-8")], APP_JS) }))
        .route("/style.css", get(|| async { ([(header::CONTENT_TYPE, "text/css; charset=utf-8")], STYLE_CSS) }))
        .route("/api/fleet", get(|State(v): State<Shared>| async move { Json(snapshot(&v)) }))
        .route("/events", get(events))
        .route("/metrics", get(metrics_text))
        .route("/frames/{site}/{robot}", get(frame))
        .with_state(view)
}

async fn events(State(view): State<Shared>) -> Sse<impl Stream<Item = Result<Event, Infallible>>> {
    let ticks = tokio::time::interval(PUSH_EVERY);
    let stream = futures_util::stream::unfold((ticks, view), |(mut ticks, view)| async move {
        ticks.tick().await;
        let json = serde_json::to_string(&snapshot(&view)).expect("a snapshot serialises");
        Some((Ok(Event::default().event("fleet").data(json)), (ticks, view)))
    });
    Sse::new(stream).keep_alive(KeepAlive::default())
}

async fn metrics_text(State(view): State<Shared>) -> Response {
    ([(header::CONTENT_TYPE, metrics::CONTENT_TYPE)], metrics::render(&snapshot(&view))).into_response()
}

async fn frame(State(view): State<Shared>, Path((site, robot)): Path<(String, String)>) -> Response {
    let view = view.lock().expect("view lock");
    if !view.frames_enabled() {
        return (StatusCode::NOT_FOUND, "frames are off: start hri-monitor with --frames to show them\n")
            .into_response();
    }
    let Ok(id) = RobotId::new(&site, &robot) else {
        return (StatusCode::BAD_REQUEST, "not a robot id\n").into_response();
    };
    match view.latest_frame(&id) {
        Some(f) => {
            ([(header::CONTENT_TYPE, "image/png"), (header::CACHE_CONTROL, "no-store")], f.to_png()).into_response()
        }
        None => (StatusCode::NOT_FOUND, "no frame from this robot yet\n").into_response(),
    }
}
