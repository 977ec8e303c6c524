//! An online study's arrivals as `mbsc serve` decides them: consent (a decline records nothing
//! but itself), the device check's refusal, Latin-square rows balanced in arrival order, the
//! cap on participants, each participant's upload bound, the platform's IDs, and a link for
//! each way a visit ends: the router answered in process (no socket is needed).

use crate::serve::{
    EXPERIMENTER_KEY, STUDY_KEY, Serves, desktop, http, in_process, post, start_url,
    study_file_with, trial_items,
};
use mbsc::bookkeeping::outbox::Item;
use rand::{RngExt, SeedableRng};
use serde_json::{Value, json};
use std::path::Path;

/// The information sheet the tests' studies show.
const SHEET: &str =
    "# Information\n\nYou will fly a lunar lander. **Your data** stay with the lab.\n";

/// A study in `dir` with the sheet as its consent text and `fields` besides.
fn consent_study(dir: &Path, fields: &str) -> (std::path::PathBuf, String) {
    std::fs::write(dir.join("consent.md"), SHEET).unwrap();
    let study = study_file_with(
        dir,
        &crate::common::one_per_block(),
        &format!("consent: Some(\"consent.md\"), {fields}"),
    );
    (study, blake3::hash(SHEET.as_bytes()).to_hex().to_string())
}

fn json_of(r: (u16, String)) -> (u16, Value) {
    let v = serde_json::from_str(&r.1).unwrap_or_else(|e| panic!("{e}: {}", r.1));
    (r.0, v)
}

/// A page's `POST path?study…&participant=id` with a JSON body.
fn page_post(srv: impl Serves, path: &str, id: &str, extra: &str, body: &Value) -> (u16, Value) {
    let target = format!("{path}?study={STUDY_KEY}&participant={id}{extra}");
    json_of(
        http(
            srv,
            "POST",
            &target,
            &[("Content-Type", "application/json")],
            body.to_string().as_bytes(),
        )
        .unwrap(),
    )
}

fn study_info(srv: impl Serves, id: &str) -> (u16, Value) {
    json_of(
        http(
            srv,
            "GET",
            &format!("/api/study?study={STUDY_KEY}&participant={id}"),
            &[],
            b"",
        )
        .unwrap(),
    )
}

/// A participant agrees and starts: their row.
fn agree(srv: impl Serves, id: &str, hash: &str) -> usize {
    let (s, a) = page_post(
        srv,
        "/api/start",
        id,
        "",
        &json!({ "consent_hash": hash, "device": desktop() }),
    );
    assert_eq!(s, 200, "{a}");
    a["plan"]["web"]["row"].as_u64().unwrap() as usize
}

fn decline(srv: impl Serves, id: &str, hash: &str) -> (u16, Value) {
    page_post(
        srv,
        "/api/decline",
        id,
        "",
        &json!({ "consent_hash": hash }),
    )
}

fn mark_returned(srv: impl Serves, id: &str) -> u16 {
    http(
        srv,
        "POST",
        &format!("/status/return?key={EXPERIMENTER_KEY}&participant={id}"),
        &[],
        b"",
    )
    .unwrap()
    .0
}

fn contact(data: &Path, id: &str) -> String {
    std::fs::read_to_string(data.join(format!("server/participants/{id}.ron"))).unwrap()
}

fn status_page(srv: impl Serves) -> String {
    let (s, page) = http(
        srv,
        "GET",
        &format!("/status?key={EXPERIMENTER_KEY}"),
        &[],
        b"",
    )
    .unwrap();
    assert_eq!(s, 200);
    page
}

#[test]
fn twelve_arrivals_fill_each_row_three_times_and_a_decline_or_a_return_frees_its_place() {
    let tmp = tempfile::tempdir().unwrap();
    let (study, hash) = consent_study(tmp.path(), "max_participants: 100");
    let data = tmp.path().join("data");
    let server = in_process(&study, &data);
    let srv = &server;
    // The page opens: the sheet, the device limits, a new participant.
    let (s, info) = study_info(srv, "P01");
    assert_eq!(s, 200, "{info}");
    assert_eq!(
        (info["arrival"].as_str(), info["consent"]["format"].as_str()),
        (Some("new"), Some("markdown"))
    );
    assert_eq!(info["consent"]["hash"].as_str(), Some(hash.as_str()));
    assert_eq!(info["device"]["min_width"].as_u64(), Some(1024));
    let rows: Vec<usize> = (1..=12)
        .map(|i| agree(srv, &format!("W{i:02}"), &hash))
        .collect();
    assert_eq!(rows, [0, 1, 2, 3, 0, 1, 2, 3, 0, 1, 2, 3]);
    assert!(
        status_page(srv)
            .contains("<td>row 0: 3</td><td>row 1: 3</td><td>row 2: 3</td><td>row 3: 3</td>")
    );
    // A decline takes no row: the next arrival gets row 0.
    let (s, end) = decline(srv, "W13", &hash);
    assert_eq!(
        (s, end["ending"].as_str(), end["link"].as_str()),
        (
            200,
            Some("no-consent"),
            Some("https://example.org/done?cc=NOCONSENT")
        )
    );
    // W06 (row 1) is marked returned: its row is the next one given, and its page is refused.
    assert_eq!(mark_returned(srv, "W06"), 303);
    assert_eq!(agree(srv, "W14", &hash), 1);
    assert_eq!(agree(srv, "W15", &hash), 0);
    assert!(
        contact(&data, "W06").contains("Returned"),
        "{}",
        contact(&data, "W06")
    );
    let page = status_page(srv);
    assert!(
        page.contains("<td>W06</td><td>returned</td>")
            && page.contains("<td>W13</td><td>declined consent</td>"),
        "{page}"
    );
    assert!(
        page.contains("<td>row 0: 4</td><td>row 1: 3</td>"),
        "{page}"
    );
    // The server's record of an agreement: the sheet's hash, the device, the row.
    let w01 = contact(&data, "W01");
    assert!(
        w01.contains("agreed:true")
            && w01.contains(&hash)
            && w01.contains("SwiftShader")
            && w01.contains("row:Some(0)"),
        "{w01}"
    );
    drop(server);
}

#[test]
fn a_hundred_arrivals_with_random_declines_and_refusals_keep_the_rows_within_one() {
    let tmp = tempfile::tempdir().unwrap();
    let (study, hash) = consent_study(tmp.path(), "max_participants: 1000");
    let data = tmp.path().join("data");
    let server = in_process(&study, &data);
    let srv = &server;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(48);
    let mut counts = [0usize; 4];
    let (mut declined, mut refused) = (0, 0);
    for i in 0..100 {
        let id = format!("{:024x}", rng.random::<u128>() >> 32);
        match rng.random_range(0..10) {
            0..=2 => {
                assert_eq!(decline(srv, &id, &hash).0, 200);
                declined += 1;
            }
            3 => {
                let phone = desktop_but(
                    json!({ "window_width": 390, "window_height": 844, "touch_only": true }),
                );
                let (s, end) = page_post(srv, "/api/refused", &id, "", &phone);
                assert_eq!(
                    (s, end["ending"].as_str()),
                    (200, Some("incompatible-device")),
                    "{end}"
                );
                refused += 1;
            }
            _ => counts[agree(srv, &id, &hash)] += 1,
        }
        let (lo, hi) = (counts.iter().min().unwrap(), counts.iter().max().unwrap());
        assert!(hi - lo <= 1, "after arrival {i}: {counts:?}");
    }
    eprintln!(
        "100 arrivals: rows {counts:?}, {declined} declined, {refused} refused by the device check"
    );
    assert!(declined > 10 && refused > 2, "{declined} {refused}");
    assert_eq!(counts.iter().sum::<usize>() + declined + refused, 100);
    drop(server);
}

/// [`desktop`] with `changes` (a JSON object) made to it.
fn desktop_but(changes: Value) -> Value {
    let mut d = serde_json::to_value(desktop()).unwrap();
    for (k, v) in changes.as_object().unwrap() {
        d[k] = v.clone();
    }
    d
}

#[test]
fn consent_comes_first_and_a_decline_records_nothing_but_itself() {
    let tmp = tempfile::tempdir().unwrap();
    let (study, hash) = consent_study(tmp.path(), "max_participants: 10");
    let data = tmp.path().join("data");
    let server = in_process(&study, &data);
    let srv = &server;
    // No consent, another sheet's hash.
    let (s, r) = page_post(
        srv,
        "/api/start",
        "P01",
        "",
        &json!({ "device": desktop() }),
    );
    assert_eq!(s, 403, "{r}");
    assert!(
        r["error"].as_str().unwrap().contains("consent first"),
        "{r}"
    );
    let (s, _) = page_post(
        srv,
        "/api/start",
        "P01",
        "",
        &json!({ "consent_hash": "abc", "device": desktop() }),
    );
    assert_eq!(s, 409);
    // A decline: the answer, its time and the hash, in the server's record only.
    assert_eq!(decline(srv, "P01", &hash).0, 200);
    let c = contact(&data, "P01");
    assert!(
        c.contains("Declined") && c.contains("agreed:false") && c.contains(&hash),
        "{c}"
    );
    assert!(!data.join("sessions/P01").exists());
    // Then a start, an upload, a second page: each refused, with the NO_CONSENT link.
    let (s, r) = page_post(
        srv,
        "/api/start",
        "P01",
        "",
        &json!({ "consent_hash": hash, "device": desktop() }),
    );
    assert_eq!(
        (s, r["ending"].as_str(), r["link"].as_str()),
        (
            403,
            Some("no-consent"),
            Some("https://example.org/done?cc=NOCONSENT")
        ),
        "{r}"
    );
    let (s, _) = post(
        srv,
        "P01",
        "",
        &[Item::Open {
            run: "intro".into(),
        }],
    )
    .unwrap();
    assert_eq!(s, 403);
    let (s, r) = study_info(srv, "P01");
    assert_eq!((s, r["ending"].as_str()), (403, Some("no-consent")), "{r}");
    assert!(!data.join("sessions/P01").exists());
    // One who agreed cannot decline afterwards (the experimenter marks them returned).
    agree(srv, "P02", &hash);
    assert_eq!(decline(srv, "P02", &hash).0, 409);
    drop(server);
}

#[test]
fn a_phone_or_a_small_window_is_refused_with_the_incompatible_device_link() {
    let tmp = tempfile::tempdir().unwrap();
    let (study, hash) = consent_study(tmp.path(), "max_participants: 10, device: (min_fps: 30.0)");
    let data = tmp.path().join("data");
    let server = in_process(&study, &data);
    let srv = &server;
    let phone =
        desktop_but(json!({ "window_width": 390, "window_height": 844, "touch_only": true }));
    let small = desktop_but(json!({ "window_width": 600, "window_height": 400 }));
    let slow = desktop_but(json!({ "fps": 12.0 }));
    for (id, device, word) in [
        ("P01", &phone, "phone"),
        ("P02", &small, "600 x 400"),
        ("P03", &slow, "12 frames"),
    ] {
        // The server checks what the page reports, as the page did.
        let (s, r) = page_post(
            srv,
            "/api/start",
            id,
            "",
            &json!({ "consent_hash": hash, "device": device }),
        );
        assert_eq!(
            (s, r["ending"].as_str()),
            (422, Some("incompatible-device")),
            "{r}"
        );
        assert!(r["error"].as_str().unwrap().contains(word), "{r}");
        let (s, r) = page_post(srv, "/api/refused", id, "", device);
        assert_eq!(
            (s, r["link"].as_str()),
            (200, Some("https://example.org/done?cc=DEVICE")),
            "{r}"
        );
        assert!(
            contact(&data, id).contains("Refused"),
            "{}",
            contact(&data, id)
        );
    }
    // A device that passes is not a refusal; one refused may try again from a larger window.
    assert_eq!(
        page_post(srv, "/api/refused", "P04", "", &json!(desktop())).0,
        422
    );
    assert_eq!(agree(srv, "P02", &hash), 0);
    let page = status_page(srv);
    assert!(page.contains("device refused: the study needs a keyboard or a gamepad: it cannot be done on a phone or a tablet; the browser window is 390 x 844 pixels, smaller than"), "{page}");
    drop(server);
}

#[test]
fn a_full_study_turns_a_new_id_away_with_its_link_and_a_return_frees_a_place() {
    let tmp = tempfile::tempdir().unwrap();
    let (study, hash) = consent_study(tmp.path(), "max_participants: 3");
    let data = tmp.path().join("data");
    let server = in_process(&study, &data);
    let srv = &server;
    assert_eq!(decline(srv, "D01", &hash).0, 200);
    for id in ["P01", "P02", "P03"] {
        agree(srv, id, &hash);
    }
    let (s, r) = study_info(srv, "P04");
    assert_eq!(
        (s, r["ending"].as_str(), r["link"].as_str()),
        (
            403,
            Some("study-full"),
            Some("https://example.org/done?cc=FULL")
        ),
        "{r}"
    );
    let (s, r) = page_post(
        srv,
        "/api/start",
        "P04",
        "",
        &json!({ "consent_hash": hash, "device": desktop() }),
    );
    assert_eq!((s, r["ending"].as_str()), (403, Some("study-full")), "{r}");
    assert!(
        r["error"].as_str().unwrap().contains("the study is full"),
        "{r}"
    );
    // Those who took part still reach the page.
    let (s, r) = study_info(srv, "P01");
    assert_eq!(
        (s, r["arrival"].as_str()),
        (403, None),
        "another page has P01's token: {r}"
    );
    assert_eq!(mark_returned(srv, "P02"), 303);
    assert_eq!(agree(srv, "P04", &hash), 1);
    assert_eq!(mark_returned(srv, "P02"), 409);
    // The experimenter lets P03 go on from another browser (the token emptied): a full study
    // still lets them in, on their row.
    let c = contact(&data, "P03");
    let token = c
        .split("token:\"")
        .nth(1)
        .unwrap()
        .split('"')
        .next()
        .unwrap();
    std::fs::write(
        data.join("server/participants/P03.ron"),
        c.replace(token, ""),
    )
    .unwrap();
    assert_eq!(study_info(srv, "P03").1["arrival"].as_str(), Some("new"));
    assert_eq!(agree(srv, "P03", &hash), 2);
    drop(server);
}

#[test]
fn uploads_past_a_participants_bound_are_refused_and_the_status_page_names_them() {
    let tmp = tempfile::tempdir().unwrap();
    // The bound at a margin of 1: 45 trials (30 s of 1 s training trials, 3, two sessions of
    // 4 + 2), and the bytes of 0.01 minutes of ticks, the trial rows and the files.
    let study = study_file_with(
        tmp.path(),
        &crate::common::one_per_block(),
        "max_participants: 10, test_options: true, limits: (margin: 1.0, flight_minutes: 0.01)",
    );
    let data = tmp.path().join("data");
    let server = in_process(&study, &data);
    let srv = &server;
    let token = |id: &str| {
        let (s, a) = json_of(http(srv, "POST", &start_url(id, None), &[], b"{}").unwrap());
        assert_eq!(s, 200, "{a}");
        a["token"].as_str().unwrap().to_string()
    };
    // Trials: the 46th start is refused (422); what came before stays.
    let p01 = token("P01");
    let mut last = 0;
    for trial in 0..60 {
        let (s, b) = post(srv, "P01", &p01, &trial_items("intro", trial, 1)).unwrap();
        last = s;
        if s != 200 {
            assert!(b.contains("started 45 trials"), "{b}");
            assert_eq!(trial, 45);
            break;
        }
    }
    assert_eq!(last, 422);
    let trials = std::fs::read_to_string(data.join("sessions/P01/intro/trials.csv")).unwrap();
    assert_eq!(trials.lines().count(), 46, "the header and 45 trials");
    // Bytes: long trials until the bound (413).
    let p02 = token("P02");
    let mut refused = None;
    for trial in 0..40 {
        let (s, b) = post(srv, "P02", &p02, &trial_items("intro", trial, 4000)).unwrap();
        if s != 200 {
            refused = Some((s, b, trial));
            break;
        }
    }
    let (s, b, trial) = refused.expect("the bytes' bound is reached");
    assert_eq!(s, 413, "{b}");
    assert!(trial > 2 && b.contains("bytes"), "{trial}: {b}");
    let page = status_page(srv);
    assert!(
        page.contains("<b>over its bound</b>: participant P01 has started 45 trials"),
        "{page}"
    );
    assert!(
        page.contains("<b>over its bound</b>: participant P02 has uploaded"),
        "{page}"
    );
    assert!(page.contains("2 over their upload bound"), "{page}");
    drop(server);
}

#[test]
fn the_platforms_ids_are_recorded_and_a_bad_one_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let (study, hash) = consent_study(tmp.path(), "max_participants: 10");
    let data = tmp.path().join("data");
    let server = in_process(&study, &data);
    let srv = &server;
    let ids =
        json!({ "study_id": "60f0c2a1b2c3d4e5f6a7b8c9", "session_id": "7a1b2c3d4e5f60718293a4b5" });
    let (s, a) = page_post(
        srv,
        "/api/start",
        "5f3a9c2e7b1d4068a9e2c7f1",
        "",
        &json!({ "consent_hash": hash, "device": desktop(), "platform": ids }),
    );
    assert_eq!(s, 200, "{a}");
    assert_eq!(a["plan"]["web"]["platform"], ids);
    let c = contact(&data, "5f3a9c2e7b1d4068a9e2c7f1");
    assert!(
        c.contains("60f0c2a1b2c3d4e5f6a7b8c9") && c.contains("7a1b2c3d4e5f60718293a4b5"),
        "{c}"
    );
    let bad = json!({ "study_id": "../x" });
    let (s, _) = page_post(
        srv,
        "/api/start",
        "P02",
        "",
        &json!({ "consent_hash": hash, "device": desktop(), "platform": bad }),
    );
    assert_eq!(s, 400);
    // Before the protocol is whole there is no completion link.
    let token = a["token"].as_str().unwrap();
    let (s, r) = json_of(
        http(
            srv,
            "GET",
            &format!(
                "/api/finish?study={STUDY_KEY}&participant=5f3a9c2e7b1d4068a9e2c7f1&token={token}"
            ),
            &[],
            b"",
        )
        .unwrap(),
    );
    assert_eq!(s, 409, "{r}");
    assert!(
        r["link"].is_null() && r["error"].as_str().unwrap().contains("not whole yet"),
        "{r}"
    );
    drop(server);
}

#[test]
fn a_participants_page_has_no_way_back_to_the_menu_and_a_reload_goes_on_at_the_next_trial() {
    use crate::drive::{menu_app_with, past_phase_notices, press, screen};
    use bevy::prelude::*;
    use mbsc::bookkeeping::outbox::{self, Outbox};
    use mbsc::session::Screen;
    let tmp = tempfile::tempdir().unwrap();
    let scene = crate::common::one_per_block();
    let study = study_file_with(tmp.path(), &scene, "max_participants: 10");
    let data = tmp.path().join("data");
    let server = in_process(&study, &data);
    let srv = &server;
    // Two earlier arrivals: P05's row is the server's 2, not its ID's 1.
    for id in ["A01", "A02"] {
        page_post(srv, "/api/start", id, "", &json!({ "device": desktop() }));
    }
    let (s, first) = page_post(
        srv,
        "/api/start",
        "P05",
        "",
        &json!({ "device": desktop() }),
    );
    assert_eq!(s, 200, "{first}");
    let start: mbsc::serve::StartAnswer = serde_json::from_value(first).unwrap();
    let row = start.plan.web.as_ref().unwrap().row;
    assert_eq!(row, 2);
    let page_app = |plan: &mbsc::session::recording::RemotePlan| {
        let mut a = menu_app_with(Path::new(""), scene.clone());
        a.insert_resource(plan.clone())
            .insert_resource(mbsc::session::ParticipantPage)
            .insert_resource(mbsc::session::latin_row::AssignedRow(
                plan.web.as_ref().unwrap().row,
            ));
        crate::recording::start_protocol(&mut a, &scene, "P05");
        a
    };
    let o = Outbox::for_participant("P05", &start.attempt);
    outbox::install(o.clone());
    let mut a = page_app(&start.plan);
    // The task's notice names no one, and Esc leads nowhere.
    assert_eq!(screen(&a), Screen::Notice);
    let notice = a
        .world()
        .resource::<mbsc::session::notice::Notice>()
        .clone();
    assert_eq!(notice.title, "Welcome: the task");
    press(&mut a, KeyCode::Escape, 1);
    assert_eq!(screen(&a), Screen::Notice);
    // The protocol follows the server's row.
    let order = mbsc::lander::get::<mbsc::study::follower::ProtocolRun>(a.world())
        .protocol
        .order
        .clone();
    assert_eq!(order, mbsc::study::protocol::latin_square(4)[2]);
    // Paused in flight: Resume is all there is.
    press(&mut a, KeyCode::Enter, 1);
    assert_eq!(screen(&a), Screen::Playing);
    press(&mut a, KeyCode::Escape, 1);
    assert_eq!(screen(&a), Screen::Paused);
    let pause = a
        .world()
        .resource::<mbsc::session::pause::PauseMenu>()
        .clone();
    assert_eq!(pause.items, mbsc::session::pause::PARTICIPANT_ITEMS);
    press(&mut a, KeyCode::ArrowDown, 2);
    press(&mut a, KeyCode::Enter, 1);
    assert_eq!(screen(&a), Screen::Playing, "the one line resumes");
    // A trial whole, the next cut short by the page closing.
    let mut sent = Vec::new();
    for _ in 0..2_000_000 {
        past_phase_notices(&mut a);
        a.update();
        sent.extend(o.take());
        if sent
            .iter()
            .filter(|i| matches!(i, Item::Trial { .. }))
            .count()
            == 1
            && mbsc::lander::get::<mbsc::state::TrialState>(a.world()).step > 30
        {
            break;
        }
    }
    sent.extend(o.abort_in_flight());
    outbox::uninstall();
    assert_eq!(post(srv, "P05", &start.token, &sent).unwrap().0, 200);
    // The reload: no menu, no offer, nothing set aside; the introduction goes on at its next
    // trial (2) after a notice, on the same row, in the same folder.
    let reload = |token: &str| {
        let (s, again) = page_post(
            srv,
            "/api/start",
            "P05",
            &format!("&token={token}"),
            &json!({}),
        );
        assert_eq!(s, 200, "{again}");
        let again: mbsc::serve::StartAnswer = serde_json::from_value(again).unwrap();
        assert_eq!(again.plan.web.as_ref().unwrap().row, 2);
        again
    };
    let again = reload(&start.token);
    let going_on = again
        .plan
        .going_on
        .as_ref()
        .expect("the interrupted introduction to go on with");
    assert_eq!(
        (
            going_on.part.as_str(),
            going_on.next_trial,
            going_on.flown.len()
        ),
        ("intro", 2, 2)
    );
    let o = Outbox::for_participant("P05", &again.attempt);
    outbox::install(o.clone());
    let mut a = page_app(&again.plan);
    assert_eq!(screen(&a), Screen::Notice, "straight to a notice");
    let notice = a
        .world()
        .resource::<mbsc::session::notice::Notice>()
        .clone();
    assert_eq!(notice.title, "Welcome back", "{notice:?}");
    assert!(
        notice.lines[1].starts_with("You are in training"),
        "{notice:?}"
    );
    let run = mbsc::lander::get::<mbsc::study::follower::ProtocolRun>(a.world());
    assert_eq!(
        (run.protocol.phase, run.protocol.in_phase),
        (mbsc::state::Phase::Training, 2)
    );
    // Fly on: the introduction, then the session, cut short again in the first Online trial.
    let mut sent = o.take();
    assert!(
        !sent
            .iter()
            .any(|i| matches!(i, Item::SetAside { .. } | Item::Open { .. })),
        "{sent:?}"
    );
    for _ in 0..20_000_000 {
        past_phase_notices(&mut a);
        a.update();
        sent.extend(o.take());
        let condition = mbsc::lander::get::<mbsc::state::ActiveCondition>(a.world()).0;
        if condition == mbsc::config::Condition::Online
            && mbsc::lander::get::<mbsc::state::TrialState>(a.world()).step > 60
        {
            break;
        }
    }
    let live = mbsc::lander::get::<mbsc::condition::online::OnlineLearner>(a.world()).clone();
    sent.extend(o.abort_in_flight());
    outbox::uninstall();
    drop(a);
    let first = sent.iter().find_map(|i| match i {
        Item::Started { trial, .. } => Some(*trial),
        _ => None,
    });
    assert_eq!(first, Some(2), "the introduction goes on at trial 2");
    assert_eq!(post(srv, "P05", &again.token, &sent).unwrap().0, 200);
    // The second reload, mid-Online: the session goes on at its last trial (the cut one
    // counts), with the Online model learned again from the recorded ticks.
    let third = reload(&again.token);
    let going_on = third
        .plan
        .going_on
        .as_ref()
        .expect("the interrupted session to go on with");
    let variant = going_on.part.clone();
    assert_ne!(variant, "intro");
    let o = Outbox::for_participant("P05", &third.attempt);
    outbox::install(o.clone());
    let mut a = page_app(&third.plan);
    let notice = a
        .world()
        .resource::<mbsc::session::notice::Notice>()
        .clone();
    assert_eq!(
        notice.lines[1], "You are in the last part: 1 trial to go.",
        "{notice:?}"
    );
    let again_learned =
        mbsc::lander::get::<mbsc::condition::online::OnlineLearner>(a.world()).clone();
    assert_eq!(
        again_learned.updates, live.updates,
        "as many samples learned again as in flight"
    );
    assert!(live.updates > 20, "{}", live.updates);
    let (k0, k1) = (&live.learner.model.k, &again_learned.learner.model.k);
    let gap = (k0 - k1).abs().max() / k0.abs().max();
    assert!(
        gap < 1e-3,
        "the Online model learned again differs from the live one by {gap} of its largest entry"
    );
    let mut sent = Vec::new();
    for _ in 0..20_000_000 {
        past_phase_notices(&mut a);
        a.update();
        sent.extend(o.take());
        let n = a.world().resource::<mbsc::session::notice::Notice>();
        if screen(&a) == Screen::Notice && n.title == "The study is finished" {
            break;
        }
    }
    outbox::uninstall();
    assert_eq!(post(srv, "P05", &third.token, &sent).unwrap().0, 200);
    // On the server: one whole participant, nothing set aside, every trial number once.
    let dir = data.join("sessions/P05");
    let part = variant;
    let variant = if part == "linear" {
        mbsc::config::Variant::Linear
    } else {
        mbsc::config::Variant::Nonlinear
    };
    assert_eq!(
        mbsc::study::completeness::participant_problems(&dir, &[variant]),
        Vec::<String>::new()
    );
    let names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    assert!(
        !names.iter().any(|n| n.contains("interrupted")),
        "{names:?}"
    );
    let mut numbers: Vec<u32> = ["intro", part.as_str()]
        .iter()
        .flat_map(|p| {
            mbsc::bookkeeping::run_folder::read_run_folder(&dir.join(p))
                .unwrap()
                .trials
        })
        .map(|t| t.row.trial)
        .collect();
    let n = numbers.len() as u32;
    numbers.sort();
    assert_eq!(numbers, (0..n).collect::<Vec<_>>());
    let record = std::fs::read_to_string(dir.join(&part).join("trials.csv")).unwrap();
    assert_eq!(
        record.matches(",aborted,").count(),
        1,
        "the closed page's Online trial: {record}"
    );
    drop(server);
}
