//! `mbsc serve`: the study server for the game in a browser (docs/online.md). It serves the
//! page, tells each page what "Run protocol" does for its participant, and writes every upload
//! into the participant's folder in the sessions layout (`store`), so `mbsc report --in
//! DATA/sessions` reads what arrived. The experimenter's status page and report are behind a
//! key of their own (`status`).
//!
//! Every refusal is an HTTP status with a one-line JSON `error`, and one line on the server's
//! standard error; the server keeps serving.

pub mod arrival;
pub mod budget;
pub mod contact;
mod disk;
mod ledger;
pub mod refusal;
pub mod status;
pub mod store;
pub mod study;

use crate::bookkeeping::outbox::Item;
use crate::config::{SceneConfig, Variant};
use axum::Router;
use axum::body::Bytes;
use axum::extract::rejection::BytesRejection;
use axum::extract::{DefaultBodyLimit, FromRequestParts, Query, State};
use axum::http::request::Parts;
use axum::http::{HeaderMap, Method, StatusCode, Uri};
use axum::response::{Html, IntoResponse, Response};
use axum::routing::{get, post};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use arrival::{Arrival, PageStart};
use refusal::Refusal;
use store::{Rules, Store};
pub use study::{ConsentText, Ending, StudyConfig};

/// `mbsc serve`'s options.
pub struct ServeOptions {
    pub study: PathBuf,
    pub data: PathBuf,
    pub page: PathBuf,
    pub listen: String,
}

struct App {
    cfg: StudyConfig,
    store: Store,
    /// The scene the pages fly, as RON.
    scene_ron: String,
    /// The information sheet, when the study asks for consent.
    consent: Option<ConsentText>,
}

type Shared = Arc<App>;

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

fn refuse(method: &Method, uri: &Uri, r: &Refusal, links: Option<&study::Links>) -> Response {
    // The key is left out of the log line.
    eprintln!("mbsc serve: {} {} {}: {}", r.status, method, uri.path(), r.why);
    let status = StatusCode::from_u16(r.status).unwrap_or(StatusCode::INTERNAL_SERVER_ERROR);
    let mut body = serde_json::json!({ "error": r.why });
    if let Some(e) = r.ending {
        body["ending"] = serde_json::to_value(e).expect("an ending serialises");
        body["link"] = serde_json::to_value(links.and_then(|l| l.of(e))).expect("a link serialises");
    }
    (status, axum::Json(body)).into_response()
}

/// What every handler reads of a request before its own work: the request line (for the log
/// line of a refusal), the headers (a key may come as an `x-mbsc-…` header) and the query's
/// parameters (a malformed query is refused).
struct Ask {
    method: Method,
    uri: Uri,
    headers: HeaderMap,
    params: Result<HashMap<String, String>, Refusal>,
}

impl<S: Send + Sync> FromRequestParts<S> for Ask {
    type Rejection = std::convert::Infallible;

    async fn from_request_parts(parts: &mut Parts, _: &S) -> Result<Self, Self::Rejection> {
        let params = Query::<HashMap<String, String>>::try_from_uri(&parts.uri)
            .map(|Query(m)| m)
            .map_err(|e| Refusal::new(400, format!("malformed query: {e}")));
        Ok(Ask {
            method: parts.method.clone(),
            uri: parts.uri.clone(),
            headers: parts.headers.clone(),
            params,
        })
    }
}

impl Ask {
    /// The parameters, once the key in `param=` (or the `x-mbsc-PARAM` header) is `expected`.
    fn keyed(&self, param: &str, expected: &str, whose: &str) -> Result<&HashMap<String, String>, Refusal> {
        let p = self.params.as_ref().map_err(Clone::clone)?;
        let given = p.get(param).map(String::as_str).or_else(|| {
            self.headers
                .get(format!("x-mbsc-{param}"))
                .and_then(|v| v.to_str().ok())
        });
        match given {
            None => Err(Refusal::new(401, format!("no {whose} key (`{param}=`)"))),
            Some(k) if constant_time_eq(k.as_bytes(), expected.as_bytes()) => Ok(p),
            Some(_) => Err(Refusal::new(403, format!("wrong {whose} key"))),
        }
    }

    /// A page's request: the study's key.
    fn study(&self, app: &App) -> Result<&HashMap<String, String>, Refusal> {
        self.keyed("study", &app.cfg.study_key, "study")
    }

    /// The experimenter's request: their key.
    fn experimenter(&self, app: &App) -> Result<&HashMap<String, String>, Refusal> {
        self.keyed("key", &app.cfg.experimenter_key, "experimenter's")
    }

    /// The answer, or the refusal with its log line (and the study's link for the end of
    /// the visit it means).
    fn answer(&self, app: &App, r: Result<impl IntoResponse, Refusal>) -> Response {
        match r {
            Ok(a) => a.into_response(),
            Err(r) => refuse(&self.method, &self.uri, &r, Some(&app.cfg.links)),
        }
    }
}

fn constant_time_eq(a: &[u8], b: &[u8]) -> bool {
    a.len() == b.len() && a.iter().zip(b).fold(0u8, |acc, (x, y)| acc | (x ^ y)) == 0
}

fn need<'a>(p: &'a HashMap<String, String>, name: &str) -> Result<&'a str, Refusal> {
    p.get(name)
        .map(String::as_str)
        .ok_or_else(|| Refusal::new(400, format!("`{name}=` is missing")))
}

/// `f` on a thread of its own (the store's writes are synced, and block).
async fn blocking<T: Send + 'static>(f: impl FnOnce() -> T + Send + 'static) -> Result<T, Refusal> {
    tokio::task::spawn_blocking(f)
        .await
        .map_err(|e| Refusal::new(500, e.to_string()))
}

/// The variant the link names (`variant=`), or the study's.
fn variant_of(app: &App, p: &HashMap<String, String>) -> Result<Variant, Refusal> {
    match p.get("variant").map(String::as_str) {
        None | Some("") => Ok(app.cfg.variant),
        Some(v) => <Variant as crate::config::Named>::parse(v).ok_or_else(|| {
            Refusal::new(
                400,
                format!("variant `{v}`: one of {}", <Variant as crate::config::Named>::names()),
            )
        }),
    }
}

/// A JSON body of type `T`, or a 400 naming what is wrong with it.
fn json_body<T: serde::de::DeserializeOwned>(body: Result<Bytes, BytesRejection>, what: &str) -> Result<T, Refusal> {
    let body = body.map_err(|e| Refusal::new(e.status().as_u16(), e.body_text()))?;
    if body.is_empty() {
        return serde_json::from_slice(b"{}").map_err(|e| Refusal::new(400, format!("{what}: {e}")));
    }
    serde_json::from_slice(&body).map_err(|e| Refusal::new(400, format!("{what}: {e}")))
}

/// `GET /api/study`: how the page opens for the participant.
async fn study_info(State(app): State<Shared>, ask: Ask) -> Response {
    let answer = async {
        let p = ask.study(&app)?;
        let id = need(p, "participant")?.to_string();
        let token = p.get("token").filter(|t| !t.is_empty()).cloned();
        let a = app.clone();
        let arrival = blocking(move || a.store.arrival(&id, token.as_deref())).await??;
        Ok(axum::Json(StudyAnswer {
            arrival,
            device: app.cfg.device.clone(),
            consent: app.consent.clone(),
        }))
    }
    .await;
    ask.answer(&app, answer)
}

/// `POST /api/start`: the protocol starts (or goes on) for the participant.
async fn start(State(app): State<Shared>, ask: Ask, body: Result<Bytes, BytesRejection>) -> Response {
    let answer = async {
        let p = ask.study(&app)?;
        let id = need(p, "participant")?.to_string();
        let variant = variant_of(&app, p)?;
        if p.contains_key("pilot") && !app.cfg.test_options {
            return Err(Refusal::new(
                403,
                "`pilot=` is a test option, and this study does not allow it",
            ));
        }
        let page: PageStart = json_body(body, "the start's body (JSON: consent_hash, device, platform)")?;
        let token = p.get("token").filter(|t| !t.is_empty()).cloned();
        let a = app.clone();
        let (token, plan) = blocking(move || a.store.start(&id, variant, token.as_deref(), &page)).await??;
        Ok(axum::Json(StartAnswer {
            token,
            plan,
            scene: app.scene_ron.clone(),
            variant,
            test_options: app.cfg.test_options,
            attempt: store::new_attempt(),
        }))
    }
    .await;
    ask.answer(&app, answer)
}

/// What a decline names: the information sheet's hash.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct DeclineBody {
    consent_hash: String,
}

/// `POST /api/decline`: the participant did not agree.
async fn decline(State(app): State<Shared>, ask: Ask, body: Result<Bytes, BytesRejection>) -> Response {
    let answer = async {
        let p = ask.study(&app)?;
        let id = need(p, "participant")?.to_string();
        let variant = variant_of(&app, p)?;
        let b: DeclineBody = json_body(body, "the decline's body (JSON: consent_hash)")?;
        let a = app.clone();
        blocking(move || a.store.decline(&id, variant, &b.consent_hash)).await??;
        Ok(axum::Json(end(&app, Ending::NoConsent)))
    }
    .await;
    ask.answer(&app, answer)
}

/// `POST /api/refused`: the device check refused the browser (the body is what it measured).
async fn refused(State(app): State<Shared>, ask: Ask, body: Result<Bytes, BytesRejection>) -> Response {
    let answer = async {
        let p = ask.study(&app)?;
        let id = need(p, "participant")?.to_string();
        let variant = variant_of(&app, p)?;
        let device: crate::experiment::web_record::DeviceReport = json_body(body, "the device check's report")?;
        let a = app.clone();
        let why = blocking(move || a.store.device_refused(&id, variant, &device)).await??;
        Ok(axum::Json(EndAnswer {
            why: Some(why),
            ..end(&app, Ending::IncompatibleDevice)
        }))
    }
    .await;
    ask.answer(&app, answer)
}

/// `GET /api/finish`: the completion link, once the server holds the whole session.
async fn finish(State(app): State<Shared>, ask: Ask) -> Response {
    let answer = async {
        let p = ask.study(&app)?;
        let id = need(p, "participant")?.to_string();
        let token = need(p, "token")?.to_string();
        let a = app.clone();
        blocking(move || a.store.finish(&id, &token)).await??;
        Ok(axum::Json(end(&app, Ending::Completed)))
    }
    .await;
    ask.answer(&app, answer)
}

fn end(app: &App, ending: Ending) -> EndAnswer {
    EndAnswer {
        ending,
        link: app.cfg.links.of(ending).map(str::to_string),
        why: None,
    }
}

async fn upload(State(app): State<Shared>, ask: Ask, body: Result<Bytes, BytesRejection>) -> Response {
    let answer = async {
        let p = ask.study(&app)?;
        let id = need(p, "participant")?.to_string();
        let token = need(p, "token")?.to_string();
        let body = body.map_err(|e| Refusal::new(e.status().as_u16(), e.body_text()))?;
        let items: Vec<Item> = parse_items(&body)?;
        let a = app.clone();
        let applied = blocking(move || a.store.upload(&id, &token, &items)).await??;
        Ok(axum::Json(UploadAnswer { applied }))
    }
    .await;
    ask.answer(&app, answer)
}

/// An upload's body: one item, or a list of them, as JSON.
fn parse_items(body: &[u8]) -> Result<Vec<Item>, Refusal> {
    #[derive(Deserialize)]
    #[serde(untagged)]
    enum Body {
        Many(Vec<Item>),
        One(Item),
    }
    let b: Body = serde_json::from_slice(body)
        .map_err(|e| Refusal::new(400, format!("the body is not an upload (JSON items): {e}")))?;
    let items = match b {
        Body::Many(v) => v,
        Body::One(i) => vec![i],
    };
    if items.is_empty() {
        return Err(Refusal::new(400, "an upload holds at least one item"));
    }
    Ok(items)
}

async fn status_page(State(app): State<Shared>, ask: Ask) -> Response {
    let answer = async {
        let key = ask.experimenter(&app)?.get("key").cloned().unwrap_or_default();
        let a = app.clone();
        Ok(Html(blocking(move || status::page(&a.store, &key)).await?))
    }
    .await;
    ask.answer(&app, answer)
}

/// `POST /status/return?key=…&participant=ID`: the experimenter marks a participant returned.
async fn mark_returned(State(app): State<Shared>, ask: Ask) -> Response {
    let answer = async {
        let p = ask.experimenter(&app)?;
        let key = need(p, "key")?.to_string();
        let id = need(p, "participant")?.to_string();
        let a = app.clone();
        blocking(move || a.store.mark_returned(&id)).await??;
        Ok(axum::response::Redirect::to(&format!("/status?key={key}")))
    }
    .await;
    ask.answer(&app, answer)
}

async fn report(State(app): State<Shared>, ask: Ask) -> Response {
    let answer = async {
        ask.experimenter(&app)?;
        let a = app.clone();
        let md = blocking(move || status::report(&a.store)).await?.map_err(|e| Refusal::new(409, e))?;
        Ok((
            [(axum::http::header::CONTENT_TYPE, "text/markdown; charset=utf-8")],
            md,
        ))
    }
    .await;
    ask.answer(&app, answer)
}

async fn not_found(method: Method, uri: Uri) -> Response {
    refuse(&method, &uri, &Refusal::new(404, "no such page"), None)
}

/// The server's routes over a store (the tests build it in process).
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
        .with_state(app)
}

/// `mbsc serve`: serves until Ctrl-C or SIGTERM (every upload it acknowledged is on the disk).
pub fn run(o: ServeOptions) -> Result<(), String> {
    let cfg = StudyConfig::load(&o.study)?;
    let scene = SceneConfig::load_or_default(cfg.scene.as_deref()).map_err(|e| e.to_string())?;
    if !o.page.join("index.html").exists() {
        eprintln!(
            "mbsc serve: warning: {} has no index.html (build the page with web/build)",
            o.page.display()
        );
    }
    let consent = cfg.consent.as_deref().map(ConsentText::read).transpose()?;
    if consent.is_none() {
        eprintln!("mbsc serve: warning: the study file names no consent text: the page asks for no consent");
    }
    let rules = Rules {
        max_participants: cfg.max_participants,
        consent_hash: consent.as_ref().map(|c| c.hash.clone()),
        device: cfg.device.clone(),
        test_options: cfg.test_options,
        budget: budget::Budget::of(&scene.protocol, scene.timing.ticks_per_second, &cfg.limits),
        rows: crate::session::latin_row::latin_square_rows(&scene.protocol),
    };
    let store = Store::open(&o.data, scene.clone(), rules)?;
    let app = Arc::new(App {
        cfg,
        store,
        scene_ron: scene.to_ron_string(),
        consent,
    });
    let rt = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .map_err(|e| format!("cannot start the server's runtime: {e}"))?;
    rt.block_on(async move {
        let listener = tokio::net::TcpListener::bind(&o.listen)
            .await
            .map_err(|e| format!("cannot listen on {}: {e}", o.listen))?;
        let addr = listener
            .local_addr()
            .map_err(|e| format!("cannot listen on {}: {e}", o.listen))?;
        println!(
            "mbsc serve: listening on http://{addr}; recording under {}",
            app.store.sessions.display()
        );
        use std::io::Write;
        let _ = std::io::stdout().flush();
        axum::serve(listener, router(app, &o.page))
            .with_graceful_shutdown(stopped())
            .await
            .map_err(|e| format!("the server stopped: {e}"))
    })
}

/// Ctrl-C or SIGTERM.
async fn stopped() {
    let term = async {
        #[cfg(unix)]
        if let Ok(mut s) = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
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
