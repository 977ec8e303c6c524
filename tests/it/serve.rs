//! `mbsc serve`, the study server: its refusals, a fuzz of bad requests, and participants
//! flown at once by the game headless, each recording through an outbox as the page does,
//! with the server killed and started again in the middle.

use crate::drive::{menu_app_with, past_phase_notices, screen};
use bevy::prelude::*;
use mbsc::bookkeeping::outbox::{self, Item, Outbox};
use mbsc::bookkeeping::trial::RunLog;
use mbsc::config::SceneConfig;
use mbsc::session::Screen;
use mbsc::state::Phase;
use rand::{RngExt, SeedableRng};
use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::Duration;

pub(crate) const STUDY_KEY: &str = "study-key-0123456789abcdef";
pub(crate) const EXPERIMENTER_KEY: &str = "experimenter-key-0123456789";

/// A study file (and its scene) in `dir`.
fn study_file(dir: &Path, scene: &SceneConfig, test_options: bool) -> PathBuf {
    study_file_with(
        dir,
        scene,
        &format!("max_participants: 100, test_options: {test_options}"),
    )
}

/// A study file (and its scene) in `dir`, with `fields` (RON) beside the keys, the scene and
/// the completion link.
pub(crate) fn study_file_with(dir: &Path, scene: &SceneConfig, fields: &str) -> PathBuf {
    let scene_path = dir.join("scene.ron");
    std::fs::write(&scene_path, scene.to_ron_string()).unwrap();
    let path = dir.join("study.ron");
    std::fs::write(
        &path,
        format!(
            "(study_key: \"{STUDY_KEY}\", experimenter_key: \"{EXPERIMENTER_KEY}\", links: (completed: Some(\"https://example.org/done?cc=ABC\"), no_consent: Some(\"https://example.org/done?cc=NOCONSENT\"), incompatible_device: Some(\"https://example.org/done?cc=DEVICE\"), study_full: Some(\"https://example.org/done?cc=FULL\")), scene: Some(\"{}\"), {fields})",
            scene_path.display()
        ),
    )
    .unwrap();
    path
}

/// A running `mbsc serve`.
pub(crate) struct Server {
    child: Child,
    pub(crate) port: u16,
    study: PathBuf,
    data: PathBuf,
}

impl Server {
    pub(crate) fn start(study: &Path, data: &Path, port: u16) -> Self {
        let mut child = Command::new(env!("CARGO_BIN_EXE_mbsc"))
            .args(["serve", "--study"])
            .arg(study)
            .arg("--data")
            .arg(data)
            .arg("--page")
            .arg(data.join("no-page"))
            .args(["--listen", &format!("127.0.0.1:{port}")])
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let mut line = String::new();
        BufReader::new(child.stdout.take().unwrap())
            .read_line(&mut line)
            .unwrap();
        let port = line
            .split("http://127.0.0.1:")
            .nth(1)
            .and_then(|r| r.split(';').next())
            .and_then(|p| p.parse().ok())
            .unwrap_or_else(|| panic!("no port in {line:?}"));
        Self {
            child,
            port,
            study: study.to_path_buf(),
            data: data.to_path_buf(),
        }
    }

    /// Killed (SIGKILL: no chance to tidy up), then started again on the same port.
    pub(crate) fn restart(&mut self) {
        self.child.kill().unwrap();
        self.child.wait().unwrap();
        for _ in 0..50 {
            let again =
                std::panic::catch_unwind(|| Server::start(&self.study, &self.data, self.port));
            if let Ok(s) = again {
                let old = std::mem::replace(self, s);
                std::mem::forget(old);
                return;
            }
            std::thread::sleep(Duration::from_millis(100));
        }
        panic!("the server did not start again");
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Where a test's requests go: a server's port on loopback (a real socket: the tests that kill
/// the server or break a connection), or the router in this process (`mbsc::serve::InProcess`).
pub(crate) trait Serves: Copy {
    fn request(
        self,
        method: &str,
        target: &str,
        headers: &[(&str, &str)],
        body: &[u8],
    ) -> Result<(u16, String), String>;
}

impl Serves for u16 {
    fn request(
        self,
        method: &str,
        target: &str,
        headers: &[(&str, &str)],
        body: &[u8],
    ) -> Result<(u16, String), String> {
        over_socket(self, method, target, headers, body)
    }
}

impl Serves for &mbsc::serve::InProcess {
    fn request(
        self,
        method: &str,
        target: &str,
        headers: &[(&str, &str)],
        body: &[u8],
    ) -> Result<(u16, String), String> {
        Ok(self.call(method, target, headers, body))
    }
}

/// The server of study file `study` recording under `data`, answered in this process.
pub(crate) fn in_process(study: &Path, data: &Path) -> mbsc::serve::InProcess {
    mbsc::serve::InProcess::open(study, data, &data.join("no-page")).unwrap()
}

/// One request: the status and the body.
pub(crate) fn http(
    to: impl Serves,
    method: &str,
    target: &str,
    headers: &[(&str, &str)],
    body: &[u8],
) -> Result<(u16, String), String> {
    to.request(method, target, headers, body)
}

/// One HTTP/1.1 request over a socket: the status and the body.
fn over_socket(
    port: u16,
    method: &str,
    target: &str,
    headers: &[(&str, &str)],
    body: &[u8],
) -> Result<(u16, String), String> {
    let mut s = TcpStream::connect(("127.0.0.1", port)).map_err(|e| e.to_string())?;
    s.set_read_timeout(Some(Duration::from_secs(20))).unwrap();
    let mut req = format!(
        "{method} {target} HTTP/1.1\r\nHost: localhost\r\nConnection: close\r\nContent-Length: {}\r\n",
        body.len()
    );
    for (k, v) in headers {
        req.push_str(&format!("{k}: {v}\r\n"));
    }
    req.push_str("\r\n");
    s.write_all(req.as_bytes()).map_err(|e| e.to_string())?;
    // A server may answer (413) before the whole body is read: a broken pipe is not an error.
    let _ = s.write_all(body);
    let mut out = Vec::new();
    s.read_to_end(&mut out).map_err(|e| e.to_string())?;
    let text = String::from_utf8_lossy(&out).into_owned();
    let status = text
        .split(' ')
        .nth(1)
        .and_then(|c| c.parse().ok())
        .ok_or_else(|| format!("no status in {text:?}"))?;
    let body = text
        .split_once("\r\n\r\n")
        .map_or("", |(_, b)| b)
        .to_string();
    Ok((status, body))
}

pub(crate) fn start_url(id: &str, token: Option<&str>) -> String {
    let mut u = format!("/api/start?study={STUDY_KEY}&participant={id}");
    if let Some(t) = token {
        u.push_str(&format!("&token={t}"));
    }
    u
}

pub(crate) fn upload_url(id: &str, token: &str) -> String {
    format!("/api/upload?study={STUDY_KEY}&participant={id}&token={token}")
}

/// What a page's device check reports on a desktop browser that passes it.
pub(crate) fn desktop() -> mbsc::web_record::DeviceReport {
    mbsc::web_record::DeviceReport {
        user_agent: "Mozilla/5.0 (X11; Linux x86_64) test".into(),
        screen_width: 1920,
        screen_height: 1080,
        window_width: 1280,
        window_height: 720,
        pixel_ratio: 1.0,
        fps: 60.0,
        webgl_renderer: "SwiftShader".into(),
        webgl2: true,
        touch_only: false,
        input: "keyboard".into(),
    }
}

/// The body of a page's start: its device check passed, no consent asked.
pub(crate) fn start_body() -> Vec<u8> {
    serde_json::to_vec(&serde_json::json!({ "device": desktop() })).unwrap()
}

fn begin(port: impl Serves, id: &str) -> mbsc::serve::StartAnswer {
    let (status, body) = http(port, "POST", &start_url(id, None), &[], &start_body()).unwrap();
    assert_eq!(status, 200, "{body}");
    serde_json::from_str(&body).unwrap()
}

pub(crate) fn post(
    port: impl Serves,
    id: &str,
    token: &str,
    items: &[Item],
) -> Result<(u16, String), String> {
    http(
        port,
        "POST",
        &upload_url(id, token),
        &[("Content-Type", "application/json")],
        serde_json::to_string(items).unwrap().as_bytes(),
    )
}

/// Every file under `root`, relative.
fn files(root: &Path) -> Vec<String> {
    crate::common::tree(root).into_keys().collect()
}

/// A trial row and its ticks, as a recording makes them, for uploads written by hand.
pub(crate) fn trial_items(run: &str, trial: u32, ticks: u32) -> Vec<Item> {
    let o = Outbox::for_participant("X", "t");
    outbox::install(o.clone());
    let mut w =
        mbsc::bookkeeping::writer::RunWriter::create_for_person(&Path::new("X").join(run)).unwrap();
    let mut row = mbsc::bookkeeping::log::TrialRow::<f32> {
        trial,
        ticks,
        ..blank_row()
    };
    w.begin_trial(&row).unwrap();
    for step in 0..ticks {
        w.write_step(&mbsc::bookkeeping::log::StepRow::<f32> {
            trial,
            step,
            ..blank_step()
        })
        .unwrap();
    }
    row.outcome = mbsc::state::Outcome::Success;
    w.end_trial(&row).unwrap();
    let items = o.take();
    // Installed outboxes live per thread: leave none behind.
    outbox::uninstall();
    items
}

fn blank_row() -> mbsc::bookkeeping::log::TrialRow<f32> {
    mbsc::bookkeeping::log::TrialRow::<f32>::blank()
}

fn blank_step() -> mbsc::bookkeeping::log::StepRow<f32> {
    mbsc::bookkeeping::log::StepRow::<f32>::blank()
}

#[test]
fn each_bad_request_is_refused_with_its_status_and_the_server_keeps_serving() {
    let tmp = tempfile::tempdir().unwrap();
    let study = study_file(tmp.path(), &crate::common::one_per_block(), false);
    let data = tmp.path().join("data");
    let server = in_process(&study, &data);
    let port = &server;
    let p01 = begin(port, "P01");
    let p02 = begin(port, "P02");
    let alive = || {
        let (s, b) = http(port, "POST", &start_url("P01", Some(&p01.token)), &[], b"").unwrap();
        assert_eq!(s, 200, "{b}");
    };
    let open = vec![Item::Open {
        run: "intro".into(),
    }];
    let status = |r: Result<(u16, String), String>| r.unwrap().0;
    // No key, a wrong key.
    assert_eq!(
        status(http(port, "POST", "/api/start?participant=P03", &[], b"")),
        401
    );
    alive();
    assert_eq!(
        status(http(
            port,
            "POST",
            "/api/start?study=nope&participant=P03",
            &[],
            b""
        )),
        403
    );
    assert_eq!(
        status(http(
            port,
            "POST",
            &format!(
                "/api/upload?study=wrong&participant=P01&token={}",
                p01.token
            ),
            &[],
            b"[]"
        )),
        403
    );
    assert_eq!(status(http(port, "GET", "/status", &[], b"")), 401);
    assert_eq!(
        status(http(
            port,
            "GET",
            &format!("/status?key={STUDY_KEY}"),
            &[],
            b""
        )),
        403
    );
    alive();
    // A `../` ID, and a path out of the participant's folder in an upload.
    assert_eq!(
        status(http(port, "POST", &start_url("../P01", None), &[], b"")),
        400
    );
    assert_eq!(
        status(http(
            port,
            "POST",
            &start_url("..%2F..%2Fetc", None),
            &[],
            b""
        )),
        400
    );
    assert_eq!(
        status(post(
            port,
            "P01",
            &p01.token,
            &[Item::Open {
                run: "../P02/intro".into()
            }]
        )),
        400
    );
    assert_eq!(
        status(post(
            port,
            "P01",
            &p01.token,
            &[Item::File {
                path: "../../x.ron".into(),
                text: "x".into()
            }]
        )),
        400
    );
    alive();
    // An oversized body.
    let big = vec![b'['; mbsc::serve::store::MAX_BODY + 10];
    assert_eq!(
        status(http(
            port,
            "POST",
            &upload_url("P01", &p01.token),
            &[],
            &big
        )),
        413
    );
    alive();
    // A malformed CSV row: a trial row with a column missing, steps of another trial.
    assert_eq!(status(post(port, "P01", &p01.token, &open)), 200);
    let mut items = trial_items("intro", 0, 5);
    let good = items.clone();
    if let Item::Started { row, .. } = &mut items[1] {
        *row = row.replacen(',', "", 1);
    }
    assert_eq!(status(post(port, "P01", &p01.token, &items[1..2])), 422);
    let mut items = good.clone();
    if let Item::Steps { lines, .. } = &mut items[2] {
        *lines = lines.replace("\n0,", "\n7,");
        *lines = format!("7{}", &lines[1..]);
    }
    assert_eq!(status(post(port, "P01", &p01.token, &items[2..3])), 422);
    // A trial row whose tick count is not what arrived.
    assert_eq!(status(post(port, "P01", &p01.token, &good[1..2])), 200);
    assert_eq!(status(post(port, "P01", &p01.token, &good[3..4])), 422);
    alive();
    // The good upload, then the same again: acknowledged as a repeat, written once.
    let (s, body) = post(port, "P01", &p01.token, &good[1..]).unwrap();
    assert_eq!(s, 200, "{body}");
    let (s, body) = post(port, "P01", &p01.token, &good).unwrap();
    assert_eq!(s, 200, "{body}");
    assert!(
        body.contains("repeat") && !body.contains("written"),
        "{body}"
    );
    let trials = std::fs::read_to_string(data.join("sessions/P01/intro/trials.csv")).unwrap();
    assert_eq!(trials.lines().count(), 2, "{trials}");
    let steps = std::fs::read_to_string(data.join("sessions/P01/intro/steps.csv")).unwrap();
    assert_eq!(steps.lines().count(), 6, "{steps}");
    // The same key with other content: refused, nothing overwritten.
    let mut changed = good.clone();
    if let Item::Trial { row, .. } = &mut changed[3] {
        *row = row.replace("success", "failure");
    }
    assert_eq!(status(post(port, "P01", &p01.token, &changed[3..4])), 409);
    // An upload for another participant: P01's token on P02, and P02's page for P01.
    assert_eq!(status(post(port, "P02", &p01.token, &open)), 403);
    assert_eq!(status(post(port, "P01", &p02.token, &open)), 403);
    assert_eq!(
        status(http(port, "POST", &start_url("P01", None), &[], b"")),
        403
    );
    // Not JSON, and an unknown item.
    assert_eq!(
        status(http(
            port,
            "POST",
            &upload_url("P01", &p01.token),
            &[],
            b"{\"kind\":\"delete\"}"
        )),
        400
    );
    assert_eq!(
        status(http(
            port,
            "POST",
            &upload_url("P01", &p01.token),
            &[],
            b"\xff\xfe"
        )),
        400
    );
    alive();
    assert!(!data.join("sessions/P02/intro").exists());
    // The experimenter's page names both participants.
    let (s, page) = http(
        port,
        "GET",
        &format!("/status?key={EXPERIMENTER_KEY}"),
        &[],
        b"",
    )
    .unwrap();
    assert_eq!(s, 200);
    assert!(
        page.contains("<td>P01</td>") && page.contains("<td>P02</td>"),
        "{page}"
    );
    drop(server);
}

#[test]
fn a_thousand_generated_bad_requests_leave_the_server_serving_and_write_nothing_else() {
    let tmp = tempfile::tempdir().unwrap();
    let study = study_file(tmp.path(), &crate::common::one_per_block(), false);
    let data = tmp.path().join("data");
    let server = Server::start(&study, &data, 0);
    let port = server.port;
    let p01 = begin(port, "P01");
    assert_eq!(
        post(
            port,
            "P01",
            &p01.token,
            &[Item::Open {
                run: "intro".into()
            }]
        )
        .unwrap()
        .0,
        200
    );
    let before: Vec<String> = files(tmp.path());
    let good = trial_items("intro", 0, 4);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(32);
    let ids = [
        "P01",
        "../P01",
        "P01/../../x",
        "",
        "a b",
        "P%2F01",
        "P01%00",
        "ÿ",
        &"x".repeat(300),
    ];
    let keys = [STUDY_KEY, "", "wrong", &STUDY_KEY[..10]];
    let mut statuses = std::collections::BTreeMap::<u16, u32>::new();
    for i in 0..1000 {
        // Half of them get past the key and name P01, so the store's own checks are reached.
        let id = if rng.random_bool(0.5) {
            "P01"
        } else {
            ids[rng.random_range(0..ids.len())]
        };
        let key = if rng.random_bool(0.5) {
            STUDY_KEY
        } else {
            keys[rng.random_range(0..keys.len())]
        };
        let token = if rng.random_bool(0.5) {
            p01.token.clone()
        } else {
            format!("{:x}", rng.random::<u64>())
        };
        let body: Vec<u8> = match rng.random_range(0..6) {
            // Random bytes.
            0 => (0..rng.random_range(0..2000))
                .map(|_| rng.random())
                .collect(),
            // A good upload cut short.
            1 => {
                let b = serde_json::to_vec(&good).unwrap();
                let n = rng.random_range(0..b.len());
                b[..n].to_vec()
            }
            // A good upload with one byte changed.
            2 => {
                let mut b = serde_json::to_vec(&good).unwrap();
                let n = rng.random_range(0..b.len());
                b[n] = rng.random();
                b
            }
            // Items with names from outside.
            3 => serde_json::to_vec(&vec![Item::File {
                path: ["../x", "models/../../y", "/etc/z", "participant.ron/../q"]
                    [rng.random_range(0..4)]
                .into(),
                text: "x".into(),
            }])
            .unwrap(),
            // A row for a run never opened.
            4 => serde_json::to_vec(&trial_items("linear", 9, 2)[1..]).unwrap(),
            _ => b"[]".to_vec(),
        };
        let target = match rng.random_range(0..4) {
            0 => format!("/api/upload?study={key}&participant={id}&token={token}"),
            1 => format!("/api/upload?participant={id}&study={key}&token={token}&token=x"),
            2 => format!(
                "/api/start?study={key}&participant={id}&variant={}",
                ["", "linear", "quadratic"][i % 3]
            ),
            _ => format!(
                "/api/upload?{}",
                String::from_utf8_lossy(&body[..body.len().min(40)]).replace(' ', "%20")
            ),
        };
        let header = [(
            "Content-Type",
            ["application/json", "text/csv", "x/\u{7f}"][i % 3],
        )];
        // A few requests break off inside the body: the connection closes early.
        let result = if i % 50 == 7 {
            let mut s = TcpStream::connect(("127.0.0.1", port)).unwrap();
            let _ = s.write_all(
                format!(
                    "POST {target} HTTP/1.1\r\nHost: x\r\nContent-Length: 5000\r\n\r\n[{{\"kind\""
                )
                .as_bytes(),
            );
            drop(s);
            continue;
        } else {
            http(port, "POST", &target, &header, &body)
        };
        if let Ok((s, _)) = result {
            *statuses.entry(s).or_default() += 1;
        }
    }
    // Still serving, and nothing written but the records the requests could write: P01's
    // start and contact, and nothing under its run folder but its headers.
    let (s, _) = http(port, "POST", &start_url("P01", Some(&p01.token)), &[], b"").unwrap();
    assert_eq!(s, 200);
    let after = files(tmp.path());
    let new: Vec<&String> = after.iter().filter(|f| !before.contains(f)).collect();
    assert!(
        new.iter()
            .all(|f| f.starts_with("data/server/participants/")
                || f.starts_with("data/server/ledger/")),
        "{new:?}"
    );
    assert!(
        statuses.keys().all(|s| (200..500).contains(s)),
        "{statuses:?}"
    );
    for s in [400, 401, 403, 409, 422] {
        assert!(statuses.contains_key(&s), "no {s} among {statuses:?}");
    }
    let trials = std::fs::read_to_string(data.join("sessions/P01/intro/trials.csv")).unwrap();
    assert_eq!(trials.lines().count(), 1, "{trials}");
    eprintln!("statuses of the fuzz: {statuses:?}");
    drop(server);
}

/// One participant flying the game's protocol headless, recording through an outbox and
/// uploading as the page does (each batch until acknowledged, across a server restart). Once
/// more than two of its trials are taken, it waits a tenth of a second at each upload until
/// `restarted` (so the restart falls mid-study, uploads in flight, however fast the machine).
fn fly_online(
    port: &std::sync::atomic::AtomicU16,
    restarted: &std::sync::atomic::AtomicBool,
    scene: &SceneConfig,
    id: &str,
) -> (u32, u32) {
    let start = begin(port.load(std::sync::atomic::Ordering::SeqCst), id);
    let o = Outbox::for_participant(id, &start.attempt);
    outbox::install(o.clone());
    let mut a = menu_app_with(Path::new(""), scene.clone());
    a.insert_resource(start.plan.clone());
    crate::recording::start_protocol(&mut a, scene, id);
    let mut pending: Vec<Item> = Vec::new();
    let (mut trials, mut retries) = (0, 0);
    let send = |pending: &mut Vec<Item>, retries: &mut u32| {
        if pending.is_empty() {
            return;
        }
        match post(
            port.load(std::sync::atomic::Ordering::SeqCst),
            id,
            &start.token,
            pending,
        ) {
            Ok((200, _)) => pending.clear(),
            Ok((s, b)) if s < 500 => panic!("{id}: refused {s}: {b}"),
            _ => *retries += 1,
        }
    };
    for n in 0..2_000_000u32 {
        past_phase_notices(&mut a);
        if mbsc::lander::get::<RunLog>(a.world()).phase == Some(Phase::Finished)
            && screen(&a) == Screen::Notice
        {
            break;
        }
        a.update();
        if n % 200 == 0 {
            let items = o.take();
            trials += items
                .iter()
                .filter(|i| matches!(i, Item::Trial { .. }))
                .count() as u32;
            pending.extend(items);
            send(&mut pending, &mut retries);
            if trials > 2 && !restarted.load(std::sync::atomic::Ordering::SeqCst) {
                std::thread::sleep(Duration::from_millis(100));
            }
        }
    }
    assert_eq!(
        screen(&a),
        Screen::Notice,
        "{id} finished on the end screen"
    );
    let items = o.take();
    trials += items
        .iter()
        .filter(|i| matches!(i, Item::Trial { .. }))
        .count() as u32;
    pending.extend(items);
    while !pending.is_empty() {
        send(&mut pending, &mut retries);
        if !pending.is_empty() {
            std::thread::sleep(Duration::from_millis(100));
        }
    }
    outbox::uninstall();
    (trials, retries)
}

#[test]
fn eight_participants_at_once_through_a_server_restart_lose_and_double_nothing() {
    use std::sync::atomic::{AtomicBool, AtomicU16, AtomicU32, Ordering};
    let tmp = tempfile::tempdir().unwrap();
    let scene = crate::common::one_per_block();
    let study = study_file(tmp.path(), &scene, false);
    let data = tmp.path().join("data");
    let mut server = Server::start(&study, &data, 0);
    let port = std::sync::Arc::new(AtomicU16::new(server.port));
    let done = std::sync::Arc::new(AtomicU32::new(0));
    let restarted = std::sync::Arc::new(AtomicBool::new(false));
    let ids: Vec<String> = (1..=8).map(|q| format!("P{q:02}")).collect();
    let flights: Vec<_> = ids
        .iter()
        .map(|id| {
            let (id, scene, port, done, restarted) = (
                id.clone(),
                scene.clone(),
                port.clone(),
                done.clone(),
                restarted.clone(),
            );
            std::thread::spawn(move || {
                let r = fly_online(&port, &restarted, &scene, &id);
                done.fetch_add(1, Ordering::SeqCst);
                r
            })
        })
        .collect();
    // Once trials have arrived from every participant, the server is killed mid-study and
    // started again on its port.
    let arrived = |data: &Path| {
        ids.iter()
            .filter(|id| {
                std::fs::read_to_string(data.join(format!("sessions/{id}/intro/trials.csv")))
                    .is_ok_and(|t| t.lines().count() > 2)
            })
            .count()
    };
    while arrived(&data) < 8 && done.load(Ordering::SeqCst) < 8 {
        std::thread::sleep(Duration::from_millis(20));
    }
    assert!(
        done.load(Ordering::SeqCst) < 8,
        "the restart came before the end of the study"
    );
    server.restart();
    restarted.store(true, Ordering::SeqCst);
    assert_eq!(server.port, port.load(Ordering::SeqCst));
    let results: Vec<(u32, u32)> = flights.into_iter().map(|f| f.join().unwrap()).collect();
    let retries: u32 = results.iter().map(|r| r.1).sum();
    eprintln!(
        "trials flown {:?}, retried uploads {retries}",
        results.iter().map(|r| r.0).collect::<Vec<_>>()
    );
    // Every trial flown is on the server once, with all its ticks.
    for (id, (flown, _)) in ids.iter().zip(&results) {
        let mut numbers = Vec::new();
        for part in ["intro", "nonlinear"] {
            let run = mbsc::bookkeeping::run_folder::read_run_folder(
                &data.join("sessions").join(id).join(part),
            )
            .unwrap();
            assert!(
                run.damage.is_empty() && run.notes.is_empty(),
                "{id}/{part}: {:?} {:?}",
                run.damage,
                run.notes
            );
            numbers.extend(run.trials.iter().map(|t| t.row.trial));
        }
        assert_eq!(numbers.len() as u32, *flown, "{id}: {numbers:?}");
        let mut sorted = numbers.clone();
        sorted.dedup();
        assert_eq!(
            sorted,
            (0..*flown).collect::<Vec<_>>(),
            "{id}: each trial once, none missing"
        );
    }
    // The report reads the eight participants as the server kept them.
    let out = tmp.path().join("report");
    let (code, stdout, stderr) = crate::common::mbsc(&[
        "report",
        "--in",
        data.join("sessions").to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stdout}{stderr}");
    let stats: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("stats.json")).unwrap()).unwrap();
    assert_eq!(
        stats["participants"],
        8,
        "{}",
        &stats.to_string()[..300.min(stats.to_string().len())]
    );
    drop(server);
}

#[test]
fn a_page_closed_mid_trial_leaves_it_aborted_and_a_reload_gets_the_resume_offer() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = crate::common::one_per_block();
    let study = study_file(tmp.path(), &scene, false);
    let data = tmp.path().join("data");
    let server = Server::start(&study, &data, 0);
    let port = server.port;
    let start = begin(port, "P04");
    let o = Outbox::for_participant("P04", &start.attempt);
    outbox::install(o.clone());
    let mut a = menu_app_with(Path::new(""), scene.clone());
    a.insert_resource(start.plan.clone());
    crate::recording::start_protocol(&mut a, &scene, "P04");
    // Two trials whole, the third cut short by the page closing.
    let ended = |o: &[Item]| o.iter().filter(|i| matches!(i, Item::Trial { .. })).count();
    let mut sent = Vec::new();
    for _ in 0..2_000_000 {
        past_phase_notices(&mut a);
        a.update();
        sent.extend(o.take());
        if ended(&sent) == 2 && mbsc::lander::get::<mbsc::state::TrialState>(a.world()).step > 30 {
            break;
        }
    }
    sent.extend(o.abort_in_flight());
    outbox::uninstall();
    assert_eq!(post(port, "P04", &start.token, &sent).unwrap().0, 200);
    let run =
        mbsc::bookkeeping::run_folder::read_run_folder(&data.join("sessions/P04/intro")).unwrap();
    assert_eq!(run.trials.len(), 3);
    let last = &run.trials[2].row;
    assert_eq!(last.outcome, mbsc::state::Outcome::Aborted);
    assert_eq!(
        last.aborted_by,
        Some(mbsc::bookkeeping::log::AbortCause::Exit)
    );
    assert!(
        last.ticks > 30 && run.damage.is_empty() && run.notes.is_empty(),
        "{last:?} {:?}",
        run.damage
    );
    // The reload: the same page (its token) is offered the restart, as the native menu offers.
    let (s, body) = http(
        port,
        "POST",
        &start_url("P04", Some(&start.token)),
        &[],
        b"",
    )
    .unwrap();
    assert_eq!(s, 200, "{body}");
    let again: mbsc::serve::StartAnswer = serde_json::from_str(&body).unwrap();
    let Ok(mbsc::session::recording::ProtocolStart::Interrupted { message }) = &again.plan.now
    else {
        panic!("{:?}", again.plan)
    };
    assert!(
        message.contains("P04's introduction was interrupted (3 trials in"),
        "{message}"
    );
    // The restart it offers moves the introduction aside on the server, and starts afresh.
    let o = Outbox::for_participant("P04", &again.attempt);
    outbox::install(o.clone());
    let mut a = menu_app_with(Path::new(""), scene.clone());
    a.insert_resource(again.plan.clone());
    crate::recording::start_protocol(&mut a, &scene, "P04");
    assert_eq!(screen(&a), Screen::Menu, "the offer is shown in the menu");
    let shown = a
        .world()
        .resource::<mbsc::session::main_menu::Menu>()
        .0
        .message
        .clone()
        .unwrap();
    assert!(shown.contains("Run protocol again restarts it"), "{shown}");
    crate::drive::press(&mut a, KeyCode::Enter, 1);
    assert_eq!(screen(&a), Screen::Notice);
    let items = o.take();
    outbox::uninstall();
    assert!(
        matches!(&items[0], Item::SetAside { part, .. } if part == "intro"),
        "{items:?}"
    );
    assert_eq!(post(port, "P04", &again.token, &items).unwrap().0, 200);
    assert!(
        data.join("sessions/P04/intro-interrupted-1/intro/trials.csv")
            .exists()
    );
    assert!(!data.join("sessions/P04/intro").exists());
    // The restarted introduction's trials, numbered from the first again, are written anew.
    outbox::install(o.clone());
    let mut sent = Vec::new();
    for _ in 0..2_000_000 {
        past_phase_notices(&mut a);
        a.update();
        sent.extend(o.take());
        if ended(&sent) == 1 {
            break;
        }
    }
    outbox::uninstall();
    let (s, body) = post(port, "P04", &again.token, &sent).unwrap();
    assert_eq!(s, 200, "{body}");
    let run =
        mbsc::bookkeeping::run_folder::read_run_folder(&data.join("sessions/P04/intro")).unwrap();
    assert_eq!(run.trials.len(), 1);
    assert_eq!(run.trials[0].row.trial, 0);
    drop(server);
}
