//! A person's data: a restarted trial is flown again and left out of the counts, a killed game
//! loses nothing flown, people's folders are closed to simulation, the participant's settings
//! are recorded, and `fit` learns from the trials the paper's recipe names.

use crate::common::{mbsc, report};
use crate::drive::*;
use bevy::prelude::*;
use mbsc::config::{Hand, SceneConfig, Variant};
use mbsc::input::roster::{PilotChoice, ScriptedPilot};
use mbsc::session::Screen;
use mbsc::session::menu_model::Item;
use mbsc::session::recording::{ProtocolStart, plan_protocol};
use mbsc::state::{Phase, TrialPhase, TrialState};
use mbsc::study::follower::ProtocolRun;
use std::io::BufRead;
use std::path::Path;

fn phase(a: &App) -> Option<Phase> {
    mbsc::lander::try_get::<ProtocolRun>(a.world()).map(|r| r.protocol.phase)
}

/// Starts "Run protocol" for `id` flown by the expert, past the notices, until `until` holds
/// on a frame where a trial is flying.
fn fly_until(a: &mut App, until: impl Fn(&App) -> bool) {
    for _ in 0..400_000 {
        press_through_notices(a);
        if until(a) {
            return;
        }
        a.update();
    }
    panic!("never reached the wanted point of the protocol");
}

/// Goes on from any notice or break screen, as the participant presses A.
fn press_through_notices(a: &mut App) {
    while screen(a) == Screen::Notice {
        press(a, KeyCode::Enter, 1);
    }
}

pub(crate) fn start_protocol(a: &mut App, scene: &SceneConfig, id: &str) {
    set_participant(a, id);
    let p = mbsc::study::participant::chosen_pilot(
        PilotChoice::Scripted(ScriptedPilot::Expert),
        scene,
        5,
    )
    .unwrap();
    mbsc::app::set_pilot(a, p);
    go_to(a, Item::Protocol);
    press(a, KeyCode::Enter, 1);
}

fn rows(path: &Path) -> Vec<csv::StringRecord> {
    csv::Reader::from_path(path)
        .unwrap()
        .records()
        .map(|r| r.unwrap())
        .collect()
}

fn column(path: &Path, name: &str) -> usize {
    let r = csv::Reader::from_path(path)
        .unwrap()
        .headers()
        .unwrap()
        .clone();
    r.iter().position(|h| h == name).unwrap()
}

#[test]
fn a_restarted_trial_in_a_block_is_flown_again_and_left_out_of_every_count() {
    let tmp = tempfile::tempdir().unwrap();
    let root = tmp.path().join("sessions");
    let scene = crate::common::one_per_block();
    let mut a = menu_app_with(&root, scene.clone());
    start_protocol(&mut a, &scene, "P04");
    // Block 1's one trial, some way into its flight: Esc, "Restart trial".
    fly_until(&mut a, |a| {
        phase(a) == Some(Phase::Block(0))
            && screen(a) == Screen::Playing
            && mbsc::lander::get::<TrialState>(a.world()).phase == TrialPhase::Flying
            && mbsc::lander::get::<TrialState>(a.world()).step > 20
    });
    let restarted = mbsc::lander::get::<TrialState>(a.world()).index;
    press(&mut a, KeyCode::Escape, 1);
    assert_eq!(screen(&a), Screen::Paused);
    press(&mut a, KeyCode::ArrowDown, 1);
    press(&mut a, KeyCode::Enter, 1);
    assert_eq!(screen(&a), Screen::Playing);
    assert_eq!(
        phase(&a),
        Some(Phase::Block(0)),
        "the block still has its trial to fly"
    );
    let t = mbsc::lander::get::<TrialState>(a.world());
    assert_eq!(
        t.index,
        restarted + 1,
        "the new attempt has a number of its own"
    );
    assert_eq!(t.last_outcome, None, "no outcome left on screen");
    fly_until(&mut a, |a| {
        mbsc::lander::try_get::<ProtocolRun>(a.world()).is_none_or(|r| r.finished())
    });
    let session = root.join("P04/nonlinear/trials.csv");
    let all = rows(&session);
    let (phase_col, by) = (column(&session, "phase"), column(&session, "aborted_by"));
    let block1: Vec<_> = all.iter().filter(|r| &r[phase_col] == "block1").collect();
    assert_eq!(block1.len(), 2, "the abandoned attempt stays in the log");
    assert_eq!(&block1[0][4], "aborted");
    assert_eq!(&block1[0][by], "restart");
    assert_ne!(&block1[1][4], "aborted", "and the block's trial was flown");
    // The game records what the Online learner learned in each Online trial, as the study
    // runner does, and the report's Online table reads it.
    let (learner, samples) = (
        column(&session, "online_learner"),
        column(&session, "online_samples"),
    );
    let online: Vec<_> = all.iter().filter(|r| &r[phase_col] == "online").collect();
    assert_eq!(online.len(), 2);
    for r in &online {
        assert_eq!(&r[learner], "raw", "{r:?}");
    }
    // The first Online trial learns (a later one may learn nothing: when the young model's
    // plan is 0 on both axes, MDA admits no held input).
    assert!(
        online[0][samples].parse::<u32>().unwrap() > 0,
        "{:?}",
        online[0]
    );
    assert!(
        block1
            .iter()
            .all(|r| r[learner].is_empty() && r[samples].is_empty())
    );
    // Every phase whole: the completeness check counts the protocol's trials only.
    assert!(
        mbsc::study::completeness::participant_problems(&root.join("P04"), &[Variant::Nonlinear])
            .is_empty()
    );
    let out = tmp.path().join("report");
    let (code, stdout, err) = report(&root, &out, &[]);
    assert_eq!(code, 0, "{stdout}\n{err}");
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("## Trials left out of the analysis"), "{md}");
    assert!(md.contains("### What the Online learner learned"), "{md}");
    assert!(
        md.contains("| P04 | 2 |"),
        "the person's second Online trial: {md}"
    );
    let listed = format!("| P04 | nonlinear | {restarted} | block1 |");
    assert!(
        md.lines()
            .any(|l| l.starts_with(&listed) && l.contains("restarted")),
        "{md}"
    );
    // The trajectory table holds one block trial per condition, not two.
    let block1_condition = &block1[1][1];
    let counted: usize = md
        .lines()
        .filter(|l| {
            l.starts_with(&format!("| {block1_condition} | success |"))
                || l.starts_with(&format!("| {block1_condition} | failure |"))
        })
        .map(|l| {
            l.split('|')
                .nth(3)
                .unwrap()
                .trim()
                .parse::<usize>()
                .unwrap()
        })
        .sum();
    assert_eq!(counted, 1, "{md}");
}

/// The crash test's child process (this test binary run again with `MBSC_CHILD_ROOT` set): a
/// game recording P07's protocol, flown by the expert, that says how far it got and flies on
/// until it is killed.
fn child_game_flies_until_killed(root: &str) {
    let scene = crate::common::one_per_block();
    let mut a = menu_app_with(Path::new(root), scene.clone());
    start_protocol(&mut a, &scene, "P07");
    let mut said = false;
    // Never outlive the test that started it.
    let end = std::time::Instant::now() + std::time::Duration::from_secs(300);
    while std::time::Instant::now() < end {
        press_through_notices(&mut a);
        a.update();
        let t = mbsc::lander::get::<TrialState>(a.world()).clone();
        if !said && t.trials_done >= 1 && t.phase == TrialPhase::Flying && t.step >= 40 {
            println!("READY {} {}", t.index, t.step);
            use std::io::Write;
            std::io::stdout().flush().unwrap();
            said = true;
        }
        if said {
            std::thread::sleep(std::time::Duration::from_millis(2));
        }
    }
}

#[test]
fn a_killed_game_loses_nothing_flown() {
    if let Ok(root) = std::env::var("MBSC_CHILD_ROOT") {
        return child_game_flies_until_killed(&root);
    }
    let tmp = tempfile::tempdir().unwrap();
    let root = tmp.path().join("sessions");
    let mut child = std::process::Command::new(std::env::current_exe().unwrap())
        .args([
            "recording::a_killed_game_loses_nothing_flown",
            "--exact",
            "--nocapture",
            "--test-threads",
            "1",
        ])
        .env("MBSC_CHILD_ROOT", &root)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let stdout = std::io::BufReader::new(child.stdout.take().unwrap());
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let ready = stdout
            .lines()
            .map_while(Result::ok)
            // libtest may print the test's name on the same line first.
            .find_map(|l| l.split_once("READY ").map(|(_, v)| v.to_string()));
        let _ = tx.send(ready);
    });
    let ready = rx.recv_timeout(std::time::Duration::from_secs(240));
    let Ok(Some(ready)) = ready else {
        let _ = child.kill();
        panic!("the child game never said it flies: {ready:?}");
    };
    let n: Vec<u32> = ready
        .split_whitespace()
        .map(|v| v.parse().unwrap())
        .collect();
    let (trial, flown) = (n[0], n[1]);
    std::thread::sleep(std::time::Duration::from_millis(200));
    child.kill().unwrap(); // SIGKILL: no exit system, no destructor runs.
    child.wait().unwrap();
    let intro = root.join("P07/intro");
    // Every tick flown before the kill is on disk, and the trial has no row.
    let steps = rows(&intro.join("steps.csv"));
    let on_disk = steps.iter().filter(|r| r[0] == *trial.to_string()).count() as u32;
    assert!(
        on_disk >= flown,
        "{on_disk} of at least {flown} ticks on disk"
    );
    assert!(
        rows(&intro.join("trials.csv"))
            .iter()
            .all(|r| r[0] != *trial.to_string())
    );
    // The resume offer counts it, recovered.
    let plan = plan_protocol(
        &root,
        "P07",
        Variant::Nonlinear,
        &crate::common::one_per_block().protocol,
        false,
    );
    let Ok(ProtocolStart::Interrupted { message }) = plan else {
        panic!("an interrupted introduction: {plan:?}");
    };
    assert!(message.contains("1 recovered after a crash"), "{message}");
    // The report names it, and replay shows it as aborted.
    let (code, _, err) = report(&root, &tmp.path().join("rep"), &[]);
    assert_eq!(code, 2);
    assert!(
        err.contains(&format!(
            "trial {trial} was cut short by a crash (recovered as aborted)"
        )),
        "{err}"
    );
    let (trials, notes) = mbsc::session::playhead::load_run(&intro).unwrap();
    let last = trials.last().unwrap();
    assert_eq!(last.row.trial, trial);
    assert!(last.recovered() && last.row.ticks >= flown);
    assert_eq!(last.row.outcome, mbsc::state::Outcome::Aborted);
    assert_eq!(
        last.row.phase,
        Some(Phase::Training),
        "its start was recorded: {last:?}"
    );
    assert!(
        notes.iter().any(|n| n.contains("recovered after a crash")),
        "{notes:?}"
    );
}

#[test]
fn the_participants_input_settings_are_recorded() {
    let tmp = tempfile::tempdir().unwrap();
    let root = tmp.path().join("sessions");
    let mut scene = crate::common::one_per_block();
    scene.protocol.trials_per_condition = 0;
    scene.protocol.online_trials = 0;
    let mut a = menu_app_with(&root, scene.clone());
    // Left-handed, side axis not inverted, a larger dead zone.
    go_to(&mut a, Item::Hand);
    press(&mut a, KeyCode::ArrowRight, 1);
    assert_eq!(
        a.world()
            .resource::<mbsc::session::main_menu::Menu>()
            .0
            .hand,
        Hand::Left
    );
    go_to(&mut a, Item::Invert);
    press(&mut a, KeyCode::ArrowRight, 1);
    go_to(&mut a, Item::DeadZone);
    press(&mut a, KeyCode::ArrowRight, 1);
    let m = a
        .world()
        .resource::<mbsc::session::main_menu::Menu>()
        .0
        .clone();
    start_protocol(&mut a, &scene, "P09");
    fly_until(&mut a, |_| root.join("P09/participant.ron").is_file());
    let text = std::fs::read_to_string(root.join("P09/participant.ron")).unwrap();
    let flat: String = text.split_whitespace().collect::<Vec<_>>().join(" ");
    assert!(flat.contains("dominant_hand: Left"), "{text}");
    assert!(
        flat.contains(&format!("invert_side_axis: {}", m.invert_side_axis)),
        "{text}"
    );
    assert!(
        flat.contains(&format!("dead_zone: {}", m.dead_zone)),
        "{text}"
    );
    assert!(flat.contains("input_devices: [ \"script\", ]"), "{text}");
    assert!(flat.contains("individual_model: ( from: \""), "{text}");
    assert!(
        flat.contains("file: \"individual.ron\", blake3: \""),
        "{text}"
    );
    let trials = root.join("P09/intro/trials.csv");
    let r = &rows(&trials)[0];
    assert_eq!(&r[column(&trials, "dominant_hand")], "left");
    assert_eq!(&r[column(&trials, "dead_zone")], m.dead_zone.to_string());
    assert_eq!(&r[column(&trials, "input_device")], "script");
}

#[test]
fn simulation_never_writes_into_a_folder_of_peoples_sessions() {
    let tmp = tempfile::tempdir().unwrap();
    let sessions = tmp.path().join("sessions");
    std::fs::create_dir_all(sessions.join("P01/intro")).unwrap();
    std::fs::write(sessions.join("P01/intro/trials.csv"), "x\n").unwrap();
    let before = crate::common::tree(&sessions);
    let out = sessions.to_str().unwrap();
    for args in [
        vec![
            "study",
            "--participants",
            "4",
            "--variant",
            "nonlinear",
            "--seed",
            "1",
            "--out",
            out,
        ],
        vec![
            "power",
            "--participants",
            "3",
            "--replicates",
            "1",
            "--out",
            out,
        ],
        vec![
            "compare",
            "--participants",
            "3",
            "--trials",
            "2",
            "--out",
            out,
        ],
        vec![
            "calibrate",
            "--participants",
            "4",
            "--replicates",
            "1",
            "--generations",
            "1",
            "--candidates",
            "4",
            "--out",
            out,
        ],
    ] {
        for resume in [false, true] {
            let mut a = args.clone();
            if resume {
                a.push("--resume");
            }
            let (code, _, err) = mbsc(&a);
            assert_eq!(code, 2, "{a:?}: {err}");
            assert!(err.contains("people's sessions (P01)"), "{a:?}: {err}");
            assert_eq!(
                crate::common::tree(&sessions),
                before,
                "{a:?} wrote nothing"
            );
        }
    }
}

#[test]
fn the_report_refuses_people_and_simulated_participants_together() {
    let tmp = tempfile::tempdir().unwrap();
    let mixed = tmp.path().join("mixed");
    let (code, _, err) = mbsc(&[
        "study",
        "--participants",
        "2",
        "--variant",
        "nonlinear",
        "--seed",
        "3",
        "--out",
        mixed.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    // A person's folder put beside them by hand (what an older mbsc let `study` do).
    std::fs::create_dir_all(mixed.join("P01/intro")).unwrap();
    let (code, _, err) = report(&mixed, &tmp.path().join("rep"), &["--allow-incomplete"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("mixes people's sessions (P01) with simulated participants (participant-00, participant-01)"),
        "{err}"
    );
}

#[test]
fn fit_learns_from_the_data_collection_trials_of_participant_folders() {
    let tmp = tempfile::tempdir().unwrap();
    let study = tmp.path().join("s");
    let (code, _, err) = mbsc(&[
        "study",
        "--participants",
        "3",
        "--variant",
        "nonlinear",
        "--seed",
        "2",
        "--out",
        study.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let p = |q: usize| study.join(format!("participant-0{q}"));
    let model = tmp.path().join("general.ron");
    let (code, out, err) = mbsc(&[
        "fit",
        "--phase",
        "data-collection",
        "--data",
        p(0).to_str().unwrap(),
        "--data",
        p(1).to_str().unwrap(),
        "--data",
        p(2).to_str().unwrap(),
        "--out",
        model.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("of 30 trials (10 from"), "{out}");
    assert!(out.contains("of other phases"), "{out}");
    // The same transitions as the study's own fit of a participant's data-collection trials.
    let one = tmp.path().join("one.ron");
    let (code, out, err) = mbsc(&[
        "fit",
        "--phase",
        "data",
        "--data",
        p(0).join("intro").to_str().unwrap(),
        "--out",
        one.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("of 10 trials"), "{out}");
    let samples = |f: &Path| {
        let t = std::fs::read_to_string(f).unwrap();
        t.lines()
            .find(|l| l.trim().starts_with("samples:"))
            .unwrap()
            .to_string()
    };
    assert_eq!(samples(&one), samples(&p(0).join("models/individual.ron")));
    // --phase on a plain trajectory file is refused, naming why.
    let (code, _, err) = mbsc(&[
        "fit",
        "--phase",
        "training",
        "--data",
        "assets/data/box2d_novice_demo.csv",
        "--out",
        tmp.path().join("x.ron").to_str().unwrap(),
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("--phase needs trials.csv"), "{err}");
    let (code, _, err) = mbsc(&["fit", "--phase", "warmup", "--data", "x", "--out", "y"]);
    assert_eq!(code, 2);
    assert!(err.contains("`warmup` is not a phase"), "{err}");
}

#[test]
fn the_protocol_says_what_comes_next_and_esc_on_a_notice_goes_back_to_the_menu() {
    use mbsc::session::notice::Notice;
    let tmp = tempfile::tempdir().unwrap();
    let root = tmp.path().join("sessions");
    let scene = crate::common::one_per_block();
    let mut a = menu_app_with(&root, scene.clone());
    start_protocol(&mut a, &scene, "P02");
    assert_eq!(screen(&a), Screen::Notice);
    // Esc on the task's notice: back to the menu, nothing recorded, nothing left behind.
    press(&mut a, KeyCode::Escape, 1);
    assert_eq!(screen(&a), Screen::Menu);
    assert!(
        menu_message(&a).contains("nothing was recorded yet"),
        "{}",
        menu_message(&a)
    );
    assert!(!root.join("P02/intro").exists());
    // "Run protocol" again starts afresh, with no restart offer.
    go_to(&mut a, Item::Protocol);
    press(&mut a, KeyCode::Enter, 1);
    assert_eq!(screen(&a), Screen::Notice, "{}", menu_message(&a));
    let task = a.world().resource::<Notice>().clone();
    assert!(task.title.contains("the task"), "{task:?}");
    assert!(
        task.lines
            .iter()
            .any(|l| l
                .contains("training: it ends after 3 successes in a row, or after 0.5 minutes")),
        "{task:?}"
    );
    press(&mut a, KeyCode::Enter, 1);
    let mut titles = Vec::new();
    let mut held_ticks = 0;
    for _ in 0..400_000 {
        a.update();
        if a.world()
            .resource::<mbsc::session::interlude::Interlude>()
            .showing()
        {
            // The last outcome shows; the next trial waits for it.
            assert_ne!(
                mbsc::lander::get::<TrialState>(a.world()).phase,
                TrialPhase::Flying
            );
            held_ticks += 1;
        }
        if screen(&a) == Screen::Notice {
            let n = a.world().resource::<Notice>().clone();
            titles.push(n.title.clone());
            if n.title == "The protocol is finished" {
                break;
            }
            assert!(
                n.lines.iter().any(|l| l.contains(" trial")),
                "says how many trials: {n:?}"
            );
            assert!(
                !n.lines
                    .iter()
                    .any(|l| l.contains("Koopman") || l.contains("User Only")),
                "the notices keep the participant blind: {n:?}"
            );
            press(&mut a, KeyCode::Enter, 1);
        }
    }
    assert_eq!(
        titles,
        [
            "Training is over",
            "Block 1 of 4",
            "Break: block 2 of 4 is next",
            "Break: block 3 of 4 is next",
            "Break: block 4 of 4 is next",
            "The last part",
            "The protocol is finished"
        ]
    );
    assert!(
        held_ticks > 10,
        "the outcome shows between trials ({held_ticks} frames)"
    );
    press(&mut a, KeyCode::Enter, 1);
    assert_eq!(screen(&a), Screen::Menu);
    // A session of the conditions alone begins with its own notice, not in flight.
    go_to(&mut a, Item::Variant);
    press(&mut a, KeyCode::ArrowRight, 1);
    go_to(&mut a, Item::Protocol);
    press(&mut a, KeyCode::Enter, 1);
    assert_eq!(screen(&a), Screen::Notice, "{}", menu_message(&a));
    assert_eq!(a.world().resource::<Notice>().title, "Welcome back, P02");
    // Esc there: back to the menu; the empty session folder is not left as an interrupted one.
    press(&mut a, KeyCode::Escape, 1);
    assert_eq!(screen(&a), Screen::Menu);
    assert!(!root.join("P02/linear").exists());
}

#[test]
fn each_condition_of_the_games_protocol_flies_with_its_autonomy() {
    // The protocol switches the condition between two trials, while a phase's notice is on
    // screen and the tick is paused; the next trial must fly with the new condition's
    // autonomy (earlier builds kept none: the switch was seen, and forgotten, while paused).
    let tmp = tempfile::tempdir().unwrap();
    let root = tmp.path().join("sessions");
    let scene = crate::common::one_per_block();
    let mut a = menu_app_with(&root, scene.clone());
    start_protocol(&mut a, &scene, "P05");
    let mut seen = Vec::new();
    for want in [
        Phase::Block(0),
        Phase::Block(1),
        Phase::Block(2),
        Phase::Block(3),
        Phase::Online,
    ] {
        fly_until(&mut a, |a| {
            phase(a) == Some(want)
                && mbsc::lander::get::<TrialState>(a.world()).phase == TrialPhase::Flying
                && mbsc::lander::get::<TrialState>(a.world()).step > 20
        });
        let c = mbsc::lander::get::<mbsc::state::ActiveCondition>(a.world()).0;
        let status = mbsc::lander::get::<mbsc::condition::ConditionStatus>(a.world());
        assert_eq!(status.installed, Some((c, Variant::Nonlinear)), "{want:?}");
        let ua = mbsc::lander::get::<mbsc::state::AutonomyCommand>(a.world()).0;
        assert_eq!(
            ua.is_some(),
            c != mbsc::config::Condition::UserOnly,
            "{want:?} {c}: {ua:?}"
        );
        seen.push(c);
    }
    assert!(mbsc::lander::try_get::<mbsc::condition::online::OnlineLearner>(a.world()).is_some());
    seen.sort_by_key(|c| format!("{c}"));
    seen.dedup();
    assert_eq!(seen.len(), 5, "{seen:?}");
}
