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
use crate::view::{lock, SharedView, Snapshot};
use axum::extract::{Path, State};
use axum::http::{header, StatusCode};
use axum::response::sse::{Event, Sse};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use axum::{Json, Router};
use futures_util::stream::Stream;
use hri_messages::fleet::RobotId;
use std::convert::Infallible;
use std::time::{Duration, Instant};
use tokio::sync::watch;

/// How often the page gets a new snapshot.
pub const PUSH_EVERY: Duration = Duration::from_millis(1000);

const INDEX_HTML: &str = include_str!("page/index.html");
const APP_JS: &str = include_str!("page/app.js");
const STYLE_CSS: &str = include_str!("page/style.css");

/// What the handlers share: the view, and the stop signal that ends the
/// event streams (a graceful shutdown waits for every open connection, and
/// an open page's stream would never end by itself).
#[derive(Clone)]
struct Served {
    view: SharedView,
    stop: watch::Receiver<bool>,
}

fn snapshot(view: &SharedView) -> Snapshot {
    lock(view).snapshot(Instant::now())
}

/// The server's routes over `view`; the event streams end when `stop` turns true.
pub fn router(view: SharedView, stop: watch::Receiver<bool>) -> Router {
    Router::new()
        .route("/", get(|| async { ([(header::CONTENT_TYPE, "text/html; charset=utf-8")], INDEX_HTML) }))
        .route("/app.js", get(|| async { ([(header::CONTENT_TYPE, "text/javascript; charset=utf-8")], APP_JS) }))
        .route("/style.css", get(|| async { ([(header::CONTENT_TYPE, "text/css; charset=utf-8")], STYLE_CSS) }))
        .route("/api/fleet", get(|State(s): State<Served>| async move { Json(snapshot(&s.view)) }))
        .route("/events", get(events))
        .route("/metrics", get(metrics_text))
        .route("/frames/{site}/{robot}", get(frame))
        .with_state(Served { view, stop })
}

async fn events(State(served): State<Served>) -> Sse<impl Stream<Item = Result<Event, Infallible>>> {
    let mut ticks = tokio::time::interval(PUSH_EVERY);
    // A page that was slow to read gets the newest snapshot, not a burst of old ones.
    ticks.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
    let stream = futures_util::stream::unfold((ticks, served), |(mut ticks, mut served)| async move {
        if *served.stop.borrow() {
            return None;
        }
        tokio::select! {
            _ = ticks.tick() => {}
            _ = served.stop.changed() => return None,
        }
        let json = serde_json::to_string(&snapshot(&served.view)).expect("a snapshot serialises");
        Some((Ok(Event::default().event("fleet").data(json)), (ticks, served)))
    });
    Sse::new(stream)
}

async fn metrics_text(State(served): State<Served>) -> Response {
    ([(header::CONTENT_TYPE, metrics::CONTENT_TYPE)], metrics::render(&snapshot(&served.view))).into_response()
}

async fn frame(State(served): State<Served>, Path((site, robot)): Path<(String, String)>) -> Response {
    let Ok(id) = RobotId::new(&site, &robot) else {
        return (StatusCode::BAD_REQUEST, "not a robot id\n").into_response();
    };
    // Copied out, so that the PNG is encoded without the view locked.
    let latest = {
        let view = lock(&served.view);
        if !view.frames_enabled() {
            return (StatusCode::NOT_FOUND, "frames are off: start hri-monitor with --frames to show them\n")
                .into_response();
        }
        view.latest_frame(&id).cloned()
    };
    match latest {
        Some(f) => {
            ([(header::CONTENT_TYPE, "image/png"), (header::CACHE_CONTROL, "no-store")], f.to_png()).into_response()
        }
        None => (StatusCode::NOT_FOUND, "no frame from this robot yet\n").into_response(),
    }
}
