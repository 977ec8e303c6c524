//! The lab's path through the game: people run the protocol from the menu, their folders are
//! the layout `mbsc report` reads, and stopping the game loses nothing.

use crate::drive::*;
use bevy::prelude::*;
use mbsc::app;
use mbsc::config::{SceneConfig, Variant};
use mbsc::input::roster::{PilotChoice, ScriptedPilot};
use mbsc::session::Screen;
use mbsc::session::main_menu::Menu;
use mbsc::session::menu_model::Item;
use mbsc::session::notice::Notice;
use mbsc::state::{TrialPhase, TrialState};
use std::path::Path;

/// Runs "Run protocol" for `id` under the menu's variant, flown by `pilot`, to its end: past
/// the task's instructions (a new participant), then the end-of-protocol screen, to the menu.
fn run_protocol(a: &mut App, scene: &SceneConfig, id: &str, pilot: PilotChoice) {
    set_participant(a, id);
    finish_protocol(a, scene, id, pilot);
}

/// "Run protocol" for the menu's participant `id`, as [`run_protocol`].
fn finish_protocol(a: &mut App, scene: &SceneConfig, id: &str, pilot: PilotChoice) {
    let p = mbsc::study::participant::chosen_pilot(pilot, scene, 5).unwrap();
    app::set_pilot(a, p);
    go_to(a, Item::Protocol);
    press(a, KeyCode::Enter, 1);
    assert_eq!(screen(a), Screen::Notice, "{id}: {}", menu_message(a));
    let n = a.world().resource::<Notice>().clone();
    if n.title.contains("the task") {
        assert!(n.lines.iter().any(|l| l.contains("0.9 m")), "{n:?}");
        assert!(
            n.lines
                .iter()
                .any(|l| l.contains("successes in a row, or after")),
            "how training ends: {n:?}"
        );
    } else {
        assert_eq!(n.title, format!("Welcome back, {id}"), "{n:?}");
    }
    press(a, KeyCode::Enter, 1);
    assert_eq!(screen(a), Screen::Playing, "{id}: {}", menu_message(a));
    for _ in 0..400_000 {
        a.update();
        past_phase_notices(a);
        if screen(a) != Screen::Playing {
            break;
        }
    }
    assert_eq!(
        screen(a),
        Screen::Notice,
        "{id}: the protocol ends on its own screen"
    );
    let n = a.world().resource::<Notice>().clone();
    assert_eq!(n.title, "The protocol is finished", "{id}: {n:?}");
    assert!(n.lines[0].contains(id), "{n:?}");
    press(a, KeyCode::Enter, 1);
    assert_eq!(screen(a), Screen::Menu, "{id}: back to the menu");
    assert_eq!(menu_message(a), "", "{id}: no stale message in the menu");
}

fn csv_rows(path: &Path) -> Vec<csv::StringRecord> {
    csv::Reader::from_path(path)
        .unwrap()
        .records()
        .map(|r| r.unwrap())
        .collect()
}

#[test]
fn three_people_run_the_protocol_from_the_menu_and_the_report_analyses_them() {
    let tmp = tempfile::tempdir().unwrap();
    let root = tmp.path().join("sessions");
    let scene = crate::common::short_protocol(4, 4, 4);
    let mut a = menu_app_with(&root, scene.clone());
    for (id, pilot) in [
        ("P01", PilotChoice::Participant(1)),
        ("P02", PilotChoice::Participant(2)),
        ("P03", PilotChoice::Participant(3)),
    ] {
        run_protocol(&mut a, &scene, id, pilot);
        let dir = root.join(id);
        for f in [
            "participant.ron",
            "intro/trials.csv",
            "intro/steps.csv",
            "nonlinear/trials.csv",
            "nonlinear/steps.csv",
            "models/individual.ron",
            "models/general.ron",
            "models/expert.ron",
        ] {
            assert!(dir.join(f).is_file(), "{id}: {f}");
        }
        // Each person's trials are counted from the first.
        let intro = csv_rows(&dir.join("intro/trials.csv"));
        assert_eq!(&intro[0][0], "0", "{id}");
        assert_eq!(
            &intro[0][3], id,
            "{id}: the pilot column names the participant"
        );
        let session = csv_rows(&dir.join("nonlinear/trials.csv"));
        assert_eq!(
            session.len() as u32,
            4 * scene.protocol.trials_per_condition + scene.protocol.online_trials,
            "{id}"
        );
        assert_eq!(
            session[0][0].parse::<usize>().unwrap(),
            intro.len(),
            "{id}: the conditions number on from the introduction"
        );
    }
    // One folder per participant, nothing else: no stray session folders.
    let mut names: Vec<String> = std::fs::read_dir(&root)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["P01", "P02", "P03"]);

    let out = tmp.path().join("report");
    let (code, stdout, err) = crate::common::report(&root, &out, &[]);
    assert_eq!(code, 0, "{stdout}\n{err}");
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("3 participants"), "{md}");
    for row in [
        "| Efficacy | Success: the condition has an effect (nonlinear) |",
        "| Generalizability | Agreement, main thruster: no effect of the model source (nonlinear) |",
        "| Online learning | Online's first ten trials",
        "| H-step error | Both models' one-step error",
    ] {
        let line = md
            .lines()
            .find(|l| l.starts_with(row))
            .unwrap_or_else(|| panic!("no row {row} in\n{md}"));
        assert!(line.contains("F(") || line.contains(" m"), "{line}");
        assert!(!line.contains("cannot be computed"), "{line}");
    }
    assert!(!md.contains("NaN"), "{md}");
}

#[test]
fn a_second_variant_runs_the_conditions_only_and_a_repeat_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = crate::common::short_protocol(4, 4, 4);
    let mut a = menu_app_with(tmp.path(), scene.clone());
    run_protocol(
        &mut a,
        &scene,
        "P04",
        PilotChoice::Scripted(ScriptedPilot::Expert),
    );
    let intro_before = std::fs::read(tmp.path().join("P04/intro/trials.csv")).unwrap();
    // The same participant, the other variant: only the blocks and Online.
    go_to(&mut a, Item::Variant);
    press(&mut a, KeyCode::ArrowRight, 1);
    assert_eq!(a.world().resource::<Menu>().0.variant, Variant::Linear);
    run_protocol(
        &mut a,
        &scene,
        "P04",
        PilotChoice::Scripted(ScriptedPilot::Expert),
    );
    let linear = csv_rows(&tmp.path().join("P04/linear/trials.csv"));
    assert!(
        linear
            .iter()
            .all(|r| &r[2] != "training" && &r[2] != "data")
    );
    assert_eq!(&linear[0][2], "block1");
    assert_eq!(
        std::fs::read(tmp.path().join("P04/intro/trials.csv")).unwrap(),
        intro_before,
        "the introduction is untouched"
    );
    // A third run of a variant the participant has: refused, nothing written.
    set_participant(&mut a, "P04");
    go_to(&mut a, Item::Protocol);
    press(&mut a, KeyCode::Enter, 1);
    assert_eq!(screen(&a), Screen::Menu);
    assert!(
        menu_message(&a).contains("already has a whole linear session"),
        "{}",
        menu_message(&a)
    );
}

/// A game in free play, `ticks` into its first trial.
fn flying_free_play(root: &Path, ticks: usize) -> App {
    let mut a = menu_app_with(root, SceneConfig::default());
    go_to(&mut a, Item::FreePlay);
    press(&mut a, KeyCode::Enter, 1);
    assert_eq!(screen(&a), Screen::Playing);
    for _ in 0..ticks {
        a.update();
    }
    assert_eq!(
        mbsc::lander::get::<TrialState>(a.world()).phase,
        TrialPhase::Flying
    );
    a
}

/// The only free-play folder of P01.
fn free_play_folder(root: &Path) -> std::path::PathBuf {
    let dirs: Vec<_> = std::fs::read_dir(root.join("P01"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert_eq!(dirs.len(), 1, "{dirs:?}");
    assert!(
        dirs[0]
            .file_name()
            .unwrap()
            .to_str()
            .unwrap()
            .starts_with("free-play-")
    );
    dirs[0].clone()
}

#[test]
fn stopping_the_game_mid_trial_records_it_as_aborted() {
    let tmp = tempfile::tempdir().unwrap();
    let mut a = flying_free_play(tmp.path(), 30);
    let steps_so_far = mbsc::lander::get::<TrialState>(a.world()).step;
    // What a closed window, SIGTERM and Ctrl-C all become: `AppExit`.
    a.world_mut().write_message(AppExit::from_code(130));
    a.update();
    let dir = free_play_folder(tmp.path());
    let trials = csv_rows(&dir.join("trials.csv"));
    assert_eq!(trials.len(), 1);
    assert_eq!(&trials[0][4], "aborted");
    // Every tick flown is there, the last one included.
    let steps = csv_rows(&dir.join("steps.csv"));
    assert!(steps.len() as u32 >= steps_so_far);
    assert_eq!(&trials[0][5], steps.len().to_string().as_str());
}

#[cfg(feature = "gui")]
#[test]
fn closing_the_window_mid_trial_records_it_as_aborted() {
    use bevy::window::{Window, WindowCloseRequested, WindowPlugin};
    let tmp = tempfile::tempdir().unwrap();
    let mut a = menu_app_with_plugins(tmp.path(), SceneConfig::default(), |a| {
        a.add_plugins(WindowPlugin {
            primary_window: None,
            ..default()
        });
    });
    let window = a.world_mut().spawn(Window::default()).id();
    go_to(&mut a, Item::FreePlay);
    press(&mut a, KeyCode::Enter, 1);
    for _ in 0..25 {
        a.update();
    }
    assert_eq!(
        mbsc::lander::get::<TrialState>(a.world()).phase,
        TrialPhase::Flying
    );
    a.world_mut().write_message(WindowCloseRequested { window });
    a.update();
    a.update();
    assert!(a.world().get_entity(window).is_err(), "the window closed");
    let trials = csv_rows(&free_play_folder(tmp.path()).join("trials.csv"));
    assert_eq!(trials.len(), 1);
    assert_eq!(&trials[0][4], "aborted");
}

#[test]
fn a_session_stopped_before_its_first_trial_ends_leaves_both_headers() {
    let tmp = tempfile::tempdir().unwrap();
    let mut a = flying_free_play(tmp.path(), 2);
    a.world_mut().write_message(AppExit::Success);
    a.update();
    let dir = free_play_folder(tmp.path());
    let trials = std::fs::read_to_string(dir.join("trials.csv")).unwrap();
    assert!(trials.starts_with("trial,condition,phase,pilot,outcome,"));
    let steps = std::fs::read_to_string(dir.join("steps.csv")).unwrap();
    assert!(steps.starts_with("trial,step,x,y,"));
}

#[test]
fn each_start_of_free_play_records_a_new_folder_counted_from_the_first_trial() {
    let tmp = tempfile::tempdir().unwrap();
    let mut a = flying_free_play(tmp.path(), 20);
    for _ in 0..2 {
        // Pause, back to the menu, start again.
        press(&mut a, KeyCode::Escape, 1);
        press(&mut a, KeyCode::ArrowDown, 2);
        press(&mut a, KeyCode::Enter, 1);
        assert_eq!(screen(&a), Screen::Menu);
        go_to(&mut a, Item::FreePlay);
        press(&mut a, KeyCode::Enter, 1);
        assert_eq!(screen(&a), Screen::Playing);
        assert_eq!(mbsc::lander::get::<TrialState>(a.world()).index, 0);
        for _ in 0..20 {
            a.update();
        }
    }
    let dirs: Vec<_> = std::fs::read_dir(tmp.path().join("P01"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert_eq!(dirs.len(), 3, "{dirs:?}");
}

/// "Back to menu" during training leaves an interrupted introduction: "Run protocol" says so
/// and how to go on; a second "Run protocol" restarts it, the old recording kept aside whole,
/// and the participant's ID (and so their Latin-square row) stays theirs.
#[test]
fn an_interrupted_introduction_is_restarted_and_kept_aside() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = crate::common::short_protocol(4, 4, 4);
    let mut a = menu_app_with(tmp.path(), scene.clone());
    set_participant(&mut a, "P05");
    go_to(&mut a, Item::Protocol);
    press(&mut a, KeyCode::Enter, 1);
    assert_eq!(screen(&a), Screen::Notice, "{}", menu_message(&a));
    press(&mut a, KeyCode::Enter, 1);
    assert_eq!(screen(&a), Screen::Playing, "{}", menu_message(&a));
    for _ in 0..300 {
        a.update();
    }
    // Pause, "Back to menu".
    press(&mut a, KeyCode::Escape, 1);
    press(&mut a, KeyCode::ArrowDown, 2);
    press(&mut a, KeyCode::Enter, 1);
    assert_eq!(screen(&a), Screen::Menu);
    let recorded = std::fs::read(tmp.path().join("P05/intro/trials.csv")).unwrap();
    assert!(csv_rows(&tmp.path().join("P05/intro/trials.csv")).len() >= 2);
    go_to(&mut a, Item::Protocol);
    press(&mut a, KeyCode::Enter, 1);
    assert_eq!(
        screen(&a),
        Screen::Menu,
        "not restarted without being asked"
    );
    let said = menu_message(&a);
    assert!(
        said.contains("P05's introduction was interrupted") && said.contains("Run protocol again"),
        "{said}"
    );
    assert!(!said.contains("os error"), "{said}");
    finish_protocol(
        &mut a,
        &scene,
        "P05",
        PilotChoice::Scripted(ScriptedPilot::Expert),
    );
    let aside = tmp.path().join("P05/intro-interrupted-1/intro/trials.csv");
    assert_eq!(
        std::fs::read(&aside).unwrap(),
        recorded,
        "the interrupted recording is kept whole"
    );
    // The new introduction and session are whole, and the report reads P05 as one participant.
    let out = tmp.path().join("report");
    let (code, stdout, err) = crate::common::report(tmp.path(), &out, &[]);
    assert_eq!(code, 0, "{stdout}\n{err}");
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("1 participant"), "{md}");
}
