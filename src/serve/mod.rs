//! `mbsc serve`: the study server for the game in a browser (docs/online.md). It serves the
//! page, tells each page what "Run protocol" does for its participant, and writes every upload
//! into the participant's folder in the sessions layout (`store`), so `mbsc report --in
//! DATA/sessions` reads what arrived. The experimenter's status page and report are behind a
//! key of their own (`status`).
//!
//! Handlers are axum's: typed extractors (the study's key, the experimenter's, the query, a
//! JSON body) that reject with a [`Refusal`], and a `Result<_, Refusal>` answer. Every refusal
//! is an HTTP status with a one-line JSON `error` (and, when it ends a participant's visit,
//! the study's link for that ending), and one line on the server's standard error, both made
//! in one layer (`refusals`); the server keeps serving.
use crate::error::{Error, Result};

pub mod arrival;
pub mod budget;
mod change;
pub mod contact;
mod disk;
mod extract;
mod ledger;
pub mod refusal;
pub mod status;
pub mod store;
pub mod study;

use crate::bookkeeping::outbox::Item;
use crate::config::{SceneConfig, Variant};
use crate::experiment::participant_folder::CheckedUpload;
use arrival::{Arrival, PageStart};
use axum::extract::{DefaultBodyLimit, Request, State};
use axum::middleware::Next;
use axum::response::{Html, IntoResponse, Redirect, Response};
use axum::routing::{get, post};
use axum::{Json, Router};
use extract::{ExperimenterKey, JsonBody, Params, StudyKey, Visit};
use refusal::Refusal;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use store::{Rules, Store};
pub use study::{ConsentText, Ending, StudyConfig};

/// `mbsc serve`'s options.
pub struct ServeOptions {
    pub study: PathBuf,
    pub data: PathBuf,
    pub page: PathBuf,
    pub listen: String,
}

/// What every request of the server shares: the study file, the store, what a page is told.
pub struct StudyServer {
    cfg: StudyConfig,
    store: Store,
    /// The scene the pages fly, as RON.
    scene_ron: String,
    /// The information sheet, when the study asks for consent.
    consent: Option<ConsentText>,
}

type Shared = Arc<StudyServer>;

/// What a page gets when it opens (`GET /api/study`): how the participant stands, the
/// device check's limits and the information sheet.
#[derive(Debug, Serialize, Deserialize)]
pub struct StudyAnswer {
    pub arrival: Arrival,
    pub device: study::DeviceLimits,
    pub consent: Option<ConsentText>,
}

/// What a page gets when it starts.
#[derive(Debug, Serialize, Deserialize)]
pub struct StartAnswer {
    pub token: String,
    pub plan: crate::session::recording::RemotePlan,
    pub scene: String,
    pub variant: Variant,
    pub test_options: bool,
    /// This page load's name (its set-asides are named by it).
    pub attempt: String,
}

/// Where a participant's visit ends: the platform's link for it (`POST /api/decline`,
/// `POST /api/refused`, `GET /api/finish`).
#[derive(Debug, Serialize, Deserialize)]
pub struct EndAnswer {
    pub ending: Ending,
    pub link: Option<String>,
    /// Why, in plain words, when the server has more to say than the ending.
    pub why: Option<String>,
}

/// What an upload did, item by item.
#[derive(Debug, Serialize)]
struct UploadAnswer {
    applied: Vec<store::Applied>,
}

/// The one layer every refusal passes: its line on the server's standard error (the request
/// line, never the key), and the study's link for the end of the visit it means.
async fn refusals(State(app): State<Shared>, req: Request, next: Next) -> Response {
    let (method, path) = (req.method().clone(), req.uri().path().to_string());
    let mut res = next.run(req).await;
    let Some(r) = res.extensions_mut().remove::<Refusal>() else {
        return res;
    };
    eprintln!("mbsc serve: {} {method} {path}: {}", r.status, r.why);
    match r.ending {
        Some(e) => r.with_link(app.cfg.links.of(e)),
        None => res,
    }
}

/// `f` on a thread of its own (the store's writes are synced, and block).
async fn blocking<T: Send + 'static>(f: impl FnOnce() -> T + Send + 'static) -> Result<T, Refusal> {
    tokio::task::spawn_blocking(f)
        .await
        .map_err(|e| Refusal::new(500, e.to_string()))
}

/// `GET /api/study`: how the page opens for the participant.
async fn study_info(
    State(app): State<Shared>,
    _: StudyKey,
    Params(v): Params<Visit>,
) -> Result<Json<StudyAnswer>, Refusal> {
    let (id, token) = (v.participant.clone(), v.token());
    let a = app.clone();
    let arrival = blocking(move || a.store.arrival(&id, token.as_deref())).await??;
    Ok(Json(StudyAnswer {
        arrival,
        device: app.cfg.device.clone(),
        consent: app.consent.clone(),
    }))
}

/// `POST /api/start`: the protocol starts (or goes on) for the participant; the body is the
/// page's report (consent_hash, device, platform).
async fn start(
    State(app): State<Shared>,
    _: StudyKey,
    Params(v): Params<Visit>,
    JsonBody(page): JsonBody<PageStart>,
) -> Result<Json<StartAnswer>, Refusal> {
    let variant = v.variant(&app)?;
    if v.pilot.is_some() && !app.cfg.test_options {
        return Err(Refusal::new(
            403,
            "`pilot=` is a test option, and this study does not allow it",
        ));
    }
    let (id, token) = (v.participant.clone(), v.token());
    let a = app.clone();
    let (token, plan) =
        blocking(move || a.store.start(&id, variant, token.as_deref(), &page)).await??;
    Ok(Json(StartAnswer {
        token,
        plan,
        scene: app.scene_ron.clone(),
        variant,
        test_options: app.cfg.test_options,
        attempt: store::new_attempt(),
    }))
}

/// What a decline names: the information sheet's hash.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct DeclineBody {
    consent_hash: String,
}

/// `POST /api/decline`: the participant did not agree.
async fn decline(
    State(app): State<Shared>,
    _: StudyKey,
    Params(v): Params<Visit>,
    JsonBody(b): JsonBody<DeclineBody>,
) -> Result<Json<EndAnswer>, Refusal> {
    let variant = v.variant(&app)?;
    let a = app.clone();
    blocking(move || a.store.decline(&v.participant, variant, &b.consent_hash)).await??;
    Ok(Json(end(&app, Ending::NoConsent)))
}

/// `POST /api/refused`: the device check refused the browser (the body is what it measured).
async fn refused(
    State(app): State<Shared>,
    _: StudyKey,
    Params(v): Params<Visit>,
    JsonBody(device): JsonBody<crate::experiment::web_record::DeviceReport>,
) -> Result<Json<EndAnswer>, Refusal> {
    let variant = v.variant(&app)?;
    let a = app.clone();
    let why = blocking(move || a.store.device_refused(&v.participant, variant, &device)).await??;
    Ok(Json(EndAnswer {
        why: Some(why),
        ..end(&app, Ending::IncompatibleDevice)
    }))
}

/// `GET /api/finish`: the completion link, once the server holds the whole session.
async fn finish(
    State(app): State<Shared>,
    _: StudyKey,
    Params(v): Params<Visit>,
) -> Result<Json<EndAnswer>, Refusal> {
    let token = v.needed_token()?;
    let a = app.clone();
    blocking(move || a.store.finish(&v.participant, &token)).await??;
    Ok(Json(end(&app, Ending::Completed)))
}

fn end(app: &StudyServer, ending: Ending) -> EndAnswer {
    EndAnswer {
        ending,
        link: app.cfg.links.of(ending).map(str::to_string),
        why: None,
    }
}

/// `POST /api/upload`: a piece of the participant's recording (one item or a list).
async fn upload(
    State(app): State<Shared>,
    _: StudyKey,
    Params(v): Params<Visit>,
    JsonBody(body): JsonBody<Upload>,
) -> Result<Json<UploadAnswer>, Refusal> {
    let token = v.needed_token()?;
    let items = body.items()?;
    let a = app.clone();
    let applied = blocking(move || a.store.upload(&v.participant, &token, &items)).await??;
    Ok(Json(UploadAnswer { applied }))
}

/// An upload's body: one item, or a list of them, as JSON.
#[derive(Deserialize)]
#[serde(untagged)]
enum Upload {
    Many(Vec<Item>),
    One(Item),
}

impl Upload {
    /// The items, each checked to stay inside the participant's folder, before any is applied.
    fn items(self) -> Result<Vec<CheckedUpload>, Refusal> {
        let items = match self {
            Upload::Many(v) => v,
            Upload::One(i) => vec![i],
        };
        if items.is_empty() {
            return Err(Refusal::new(400, "an upload holds at least one item"));
        }
        Ok(items
            .into_iter()
            .map(CheckedUpload::new)
            .collect::<Result<_>>()?)
    }
}

/// `GET /status?key=…`: the experimenter's status page.
async fn status_page(
    State(app): State<Shared>,
    ExperimenterKey(key): ExperimenterKey,
) -> Result<Html<String>, Refusal> {
    let a = app.clone();
    Ok(Html(blocking(move || status::page(&a.store, &key)).await?))
}

/// Who the experimenter marks returned (`participant=`).
#[derive(Deserialize)]
struct Returned {
    participant: String,
}

/// `POST /status/return?key=…&participant=ID`: the experimenter marks a participant returned.
async fn mark_returned(
    State(app): State<Shared>,
    ExperimenterKey(key): ExperimenterKey,
    Params(r): Params<Returned>,
) -> Result<Redirect, Refusal> {
    let a = app.clone();
    blocking(move || a.store.mark_returned(&r.participant)).await??;
    Ok(Redirect::to(&format!("/status?key={key}")))
}

/// `GET /report?key=…`: `mbsc report` on the whole sessions, as Markdown.
async fn report(
    State(app): State<Shared>,
    _: ExperimenterKey,
) -> Result<impl IntoResponse, Refusal> {
    let a = app.clone();
    let md = blocking(move || status::report(&a.store))
        .await?
        .map_err(|e| Refusal::new(409, e))?;
    Ok((
        [(
            axum::http::header::CONTENT_TYPE,
            "text/markdown; charset=utf-8",
        )],
        md,
    ))
}

async fn not_found() -> Refusal {
    Refusal::new(404, "no such page")
}

/// The server's routes over a study (`serve::in_process` gives the tests one without a socket).
fn router(app: Shared, page: &Path) -> Router {
    // `web/build` writes the module brotli'd and gzipped beside it: each browser gets the
    // smallest it takes.
    let files = tower_http::services::ServeDir::new(page)
        .precompressed_br()
        .precompressed_gzip()
        .fallback(get(not_found));
    Router::new()
        .route("/api/study", get(study_info))
        .route("/api/start", post(start))
        .route("/api/decline", post(decline))
        .route("/api/refused", post(refused))
        .route("/api/finish", get(finish))
        .route("/api/upload", post(upload))
        .route("/status", get(status_page))
        .route("/status/return", post(mark_returned))
        .route("/report", get(report))
        .fallback_service(files)
        .layer(DefaultBodyLimit::max(store::MAX_BODY))
        .layer(axum::middleware::from_fn_with_state(app.clone(), refusals))
        .with_state(app)
}

impl StudyServer {
    /// The study of study file `study`, recording under `data`, serving the page in `page`.
    pub fn open(study: &Path, data: &Path, page: &Path) -> Result<Self> {
        let cfg = StudyConfig::load(study)?;
        let scene = SceneConfig::load_or_default(cfg.scene.as_deref())?;
        if !page.join("index.html").exists() {
            eprintln!(
                "mbsc serve: warning: {} has no index.html (build the page with web/build)",
                page.display()
            );
        }
        let consent = cfg.consent.as_deref().map(ConsentText::read).transpose()?;
        if consent.is_none() {
            eprintln!(
                "mbsc serve: warning: the study file names no consent text: the page asks for no consent"
            );
        }
        let rules = Rules {
            max_participants: cfg.max_participants,
            consent_hash: consent.as_ref().map(|c| c.hash.clone()),
            device: cfg.device.clone(),
            test_options: cfg.test_options,
            budget: budget::Budget::of(&scene.protocol, scene.timing.ticks_per_second, &cfg.limits),
            rows: crate::session::latin_row::latin_square_rows(&scene.protocol),
        };
        let store = Store::open(data, scene.clone(), rules)?;
        Ok(Self {
            cfg,
            store,
            scene_ron: scene.to_ron_string(),
            consent,
        })
    }
}

/// The server's routes, answered in this process without a socket (the tests that need no
/// real connection): one request at a time, on a runtime of its own.
pub struct InProcess {
    router: Router,
    rt: tokio::runtime::Runtime,
}

impl InProcess {
    /// The study of study file `study`, recording under `data`, serving `page`.
    pub fn open(study: &Path, data: &Path, page: &Path) -> Result<Self> {
        let app = Arc::new(StudyServer::open(study, data, page)?);
        let rt = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(1)
            .enable_all()
            .build()
            .map_err(|e| Error::stopped(format!("cannot start the server's runtime: {e}")))?;
        Ok(Self {
            router: router(app, page),
            rt,
        })
    }

    /// `method uri` with `headers` and `body`: the status and the body as text.
    pub fn call(
        &self,
        method: &str,
        uri: &str,
        headers: &[(&str, &str)],
        body: &[u8],
    ) -> (u16, String) {
        use tower::ServiceExt;
        let mut req = axum::http::Request::builder().method(method).uri(uri);
        for (k, v) in headers {
            req = req.header(*k, *v);
        }
        let req = req
            .body(axum::body::Body::from(body.to_vec()))
            .expect("a request the test wrote");
        self.rt.block_on(async {
            let res = self
                .router
                .clone()
                .oneshot(req)
                .await
                .expect("the router answers");
            let status = res.status().as_u16();
            let bytes = axum::body::to_bytes(res.into_body(), usize::MAX)
                .await
                .expect("the body reads");
            (status, String::from_utf8_lossy(&bytes).into_owned())
        })
    }
}

/// `mbsc serve`: serves until Ctrl-C or SIGTERM (every upload it acknowledged is on the disk).
pub fn run(o: ServeOptions) -> Result<()> {
    let app = Arc::new(StudyServer::open(&o.study, &o.data, &o.page)?);
    let rt = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .map_err(|e| Error::stopped(format!("cannot start the server's runtime: {e}")))?;
    rt.block_on(async move {
        let listener = tokio::net::TcpListener::bind(&o.listen)
            .await
            .map_err(|e| Error::stopped(format!("cannot listen on {}: {e}", o.listen)))?;
        let addr = listener
            .local_addr()
            .map_err(|e| Error::stopped(format!("cannot listen on {}: {e}", o.listen)))?;
        println!(
            "mbsc serve: listening on http://{addr}; recording under {}",
            app.store.sessions.display()
        );
        use std::io::Write;
        let _ = std::io::stdout().flush();
        axum::serve(listener, router(app, &o.page))
            .with_graceful_shutdown(stopped())
            .await
            .map_err(|e| Error::stopped(format!("the server stopped: {e}")))
    })
}

/// Ctrl-C or SIGTERM.
async fn stopped() {
    let term = async {
        #[cfg(unix)]
        if let Ok(mut s) = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate())
        {
            s.recv().await;
        }
        #[cfg(not(unix))]
        std::future::pending::<()>().await;
    };
    tokio::select! {
        _ = tokio::signal::ctrl_c() => {}
        () = term => {}
    }
    println!("mbsc serve: stopping");
}
