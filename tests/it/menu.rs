//! The menu, pause and the gamepad's comings and goings, driven headless by injected key and
//! pad events.

use crate::drive::*;
use bevy::input::gamepad::{GamepadConnection, GamepadConnectionEvent};
use bevy::input::keyboard::Key;
use bevy::prelude::*;
use mbsc::config::AllocationRule;
use mbsc::config::Condition;
use mbsc::config::SceneConfig;
use mbsc::session::Screen;
use mbsc::session::main_menu::Menu;
use mbsc::session::menu_model::Item;
use mbsc::session::pause::PauseMenu;
use mbsc::state::ActiveCondition;
use mbsc::state::AutonomyCommand;
use mbsc::state::TrialState;

/// Whether control ticks are stopped: five frames record no tick and move no trial on.
fn ticks_stopped(a: &mut App) -> bool {
    let at = |a: &App| {
        let t = mbsc::lander::get::<TrialState>(a.world());
        (t.total_ticks, t.step, t.index, t.phase)
    };
    let before = at(a);
    for _ in 0..5 {
        a.update();
    }
    at(a) == before
}

#[test]
fn picking_a_condition_and_starting_enters_it() {
    let tmp = tempfile::tempdir().unwrap();
    let mut a = menu_app(tmp.path());
    assert_eq!(screen(&a), Screen::Menu);
    assert!(ticks_stopped(&mut a), "no ticks in the menu");
    assert_eq!(
        a.world().resource::<Menu>().0.item(),
        mbsc::session::menu_model::Item::Participant,
        "the menu opens on the participant ID"
    );
    // Down from the ID to "Condition", three to the right: Expert.
    press(&mut a, KeyCode::ArrowDown, 4);
    press(&mut a, KeyCode::ArrowRight, 3);
    assert_eq!(a.world().resource::<Menu>().0.condition, Condition::Expert);
    // Two to the right on "Allocation": linear blending, for this session.
    go_to(&mut a, Item::Allocation);
    press(&mut a, KeyCode::ArrowRight, 2);
    assert_eq!(a.world().resource::<Menu>().0.rule, AllocationRule::Blend);
    go_to(&mut a, Item::FreePlay);
    press(&mut a, KeyCode::Enter, 1);
    assert_eq!(screen(&a), Screen::Playing, "{}", menu_message(&a));
    assert_eq!(
        mbsc::lander::get::<ActiveCondition>(a.world()).0,
        Condition::Expert
    );
    assert_eq!(
        a.world().resource::<mbsc::state::Scene>().allocation.rule,
        AllocationRule::Blend
    );
    assert!(!ticks_stopped(&mut a), "ticks run in play");
    assert!(
        mbsc::lander::get::<AutonomyCommand>(a.world()).0.is_some(),
        "the expert model's autonomy runs"
    );
    let sessions: Vec<_> = std::fs::read_dir(tmp.path().join("P01")).unwrap().collect();
    assert_eq!(sessions.len(), 1, "one new session folder");
}

#[test]
fn pause_resume_restart_and_back_to_menu() {
    let tmp = tempfile::tempdir().unwrap();
    let mut a = menu_app(tmp.path());
    go_to(&mut a, Item::FreePlay);
    press(&mut a, KeyCode::Enter, 1);
    for _ in 0..20 {
        a.update();
    }
    assert_eq!(screen(&a), Screen::Playing);
    press(&mut a, KeyCode::Escape, 1);
    assert_eq!(screen(&a), Screen::Paused);
    let frozen = mbsc::lander::get::<TrialState>(a.world()).total_ticks;
    for _ in 0..10 {
        a.update();
    }
    assert_eq!(
        mbsc::lander::get::<TrialState>(a.world()).total_ticks,
        frozen,
        "nothing moves while paused"
    );
    press(&mut a, KeyCode::Escape, 1);
    assert_eq!(screen(&a), Screen::Playing);
    assert!(mbsc::lander::get::<TrialState>(a.world()).total_ticks > frozen);
    // Restart trial.
    press(&mut a, KeyCode::Escape, 1);
    press(&mut a, KeyCode::ArrowDown, 1);
    let index = mbsc::lander::get::<TrialState>(a.world()).index;
    press(&mut a, KeyCode::Enter, 1);
    assert_eq!(screen(&a), Screen::Playing);
    assert_eq!(
        mbsc::lander::get::<TrialState>(a.world()).index,
        index + 1,
        "a new trial"
    );
    // Back to menu.
    for _ in 0..10 {
        a.update();
    }
    press(&mut a, KeyCode::Escape, 1);
    press(&mut a, KeyCode::ArrowDown, 2);
    press(&mut a, KeyCode::Enter, 1);
    assert_eq!(screen(&a), Screen::Menu);
    let dir = std::fs::read_dir(tmp.path().join("P01"))
        .unwrap()
        .next()
        .unwrap()
        .unwrap()
        .path();
    let trials = std::fs::read_to_string(dir.join("trials.csv")).unwrap();
    assert_eq!(trials.matches(",aborted,").count(), 2, "{trials}");
}

#[test]
fn the_pad_drives_the_menu_and_unplugging_pauses_until_replugged() {
    let tmp = tempfile::tempdir().unwrap();
    let mut a = menu_app(tmp.path());
    let pad = a.world_mut().spawn_empty().id();
    connect(&mut a, pad);
    for _ in 0..4 {
        pad_button(&mut a, pad, GamepadButton::DPadDown);
    }
    pad_button(&mut a, pad, GamepadButton::DPadRight);
    assert_eq!(
        a.world().resource::<Menu>().0.condition,
        Condition::Individual
    );
    pad_button(&mut a, pad, GamepadButton::DPadRight);
    pad_button(&mut a, pad, GamepadButton::DPadDown);
    pad_button(&mut a, pad, GamepadButton::DPadDown);
    pad_button(&mut a, pad, GamepadButton::DPadDown);
    pad_button(&mut a, pad, GamepadButton::DPadDown);
    pad_button(&mut a, pad, GamepadButton::South);
    assert_eq!(screen(&a), Screen::Playing);
    assert_eq!(
        mbsc::lander::get::<ActiveCondition>(a.world()).0,
        Condition::General
    );
    for _ in 0..5 {
        a.update();
    }
    a.world_mut().write_message(GamepadConnectionEvent::new(
        pad,
        GamepadConnection::Disconnected,
    ));
    a.update();
    a.update();
    assert_eq!(screen(&a), Screen::Paused);
    assert!(
        a.world()
            .resource::<PauseMenu>()
            .reason
            .as_deref()
            .unwrap_or("")
            .contains("unplugged")
    );
    // Esc does not resume without the pad.
    press(&mut a, KeyCode::Escape, 1);
    assert_eq!(screen(&a), Screen::Paused);
    connect(&mut a, pad);
    assert_eq!(screen(&a), Screen::Playing);
}

#[test]
fn odd_ids_and_missing_models_are_refused_with_a_message() {
    let tmp = tempfile::tempdir().unwrap();
    let mut a = menu_app(tmp.path());
    press(&mut a, KeyCode::Backspace, 3);
    go_to(&mut a, Item::FreePlay);
    press(&mut a, KeyCode::Enter, 1);
    assert_eq!(screen(&a), Screen::Menu);
    assert_eq!(menu_message(&a), "enter a participant ID first");
    go_to(&mut a, Item::Participant);
    assert_eq!(
        menu_message(&a),
        "enter a participant ID first",
        "moving the cursor keeps the message"
    );
    type_text(&mut a, "../x");
    assert_eq!(
        menu_message(&a),
        "",
        "changing the ID clears the stale message"
    );
    assert_eq!(a.world().resource::<Menu>().0.participant, "../x");
    go_to(&mut a, Item::FreePlay);
    press(&mut a, KeyCode::Enter, 1);
    assert_eq!(screen(&a), Screen::Menu);
    assert!(menu_message(&a).contains("not a usable participant ID"));
    go_to(&mut a, Item::Participant);
    press(&mut a, KeyCode::Backspace, 4);
    type_text(&mut a, "P09");
    // Individual before any data collection: refused.
    press(&mut a, KeyCode::ArrowDown, 4);
    press(&mut a, KeyCode::ArrowRight, 1);
    go_to(&mut a, Item::FreePlay);
    press(&mut a, KeyCode::Enter, 1);
    assert_eq!(screen(&a), Screen::Menu);
    assert!(menu_message(&a).contains("Individual Koopman needs a model"));
    assert!(
        !tmp.path().join("P09").exists(),
        "nothing recorded for a refused start"
    );
}

#[test]
fn the_protocol_runs_from_the_menu_and_saves_the_individual_model() {
    let tmp = tempfile::tempdir().unwrap();
    let mut scene = SceneConfig::default();
    scene.protocol.training_minutes = 0.0;
    scene.protocol.data_collection_trials = 2;
    scene.protocol.trials_per_condition = 1;
    scene.protocol.online_trials = 1;
    let mut a = menu_app_with(tmp.path(), scene);
    // Nobody flies: each trial ends when the lander falls onto its legs.
    go_to(&mut a, Item::Protocol);
    press(&mut a, KeyCode::Enter, 1);
    assert_eq!(
        screen(&a),
        Screen::Notice,
        "the task's instructions come first"
    );
    assert!(ticks_stopped(&mut a), "no ticks on a notice");
    press(&mut a, KeyCode::Enter, 1);
    assert_eq!(screen(&a), Screen::Playing, "{}", menu_message(&a));
    let mut seen = vec![];
    for k in 0..20_000 {
        a.update();
        let c = mbsc::lander::get::<ActiveCondition>(a.world()).0;
        if seen.last() != Some(&c) {
            seen.push(c);
        }
        // The player holds Left (a flight key, and the menu's "change") from the Online block.
        if k == 0 {
            hold(&mut a, KeyCode::ArrowLeft, Key::ArrowLeft);
        }
        past_phase_notices(&mut a);
        if screen(&a) != Screen::Playing {
            break;
        }
    }
    assert_eq!(
        screen(&a),
        Screen::Notice,
        "the protocol ends on its own screen"
    );
    // Held keys, and their repeats, do nothing on the notice or in the menu after it.
    repeat(&mut a, KeyCode::ArrowLeft, Key::ArrowLeft);
    assert_eq!(screen(&a), Screen::Notice);
    press(&mut a, KeyCode::Enter, 1);
    assert_eq!(screen(&a), Screen::Menu, "Enter returns to the menu");
    let before = a.world().resource::<Menu>().0.clone();
    repeat(&mut a, KeyCode::ArrowLeft, Key::ArrowLeft);
    assert_eq!(
        a.world().resource::<Menu>().0,
        before,
        "a held key changed the menu"
    );
    assert_eq!(
        menu_message(&a),
        "",
        "the end of the protocol is no error in the menu"
    );
    // Released and pressed again, the key works.
    release(&mut a, KeyCode::ArrowLeft, Key::ArrowLeft);
    go_to(&mut a, Item::Participant);
    press(&mut a, KeyCode::ArrowLeft, 1);
    assert_eq!(a.world().resource::<Menu>().0.participant, "P00");
    // P01 takes row 1 of the Latin square: data collection (User Only), the four blocks, Online.
    let order =
        mbsc::study::protocol::Protocol::new(Default::default(), 1, 10.0).block_conditions();
    let mut want = vec![Condition::UserOnly];
    for c in order.into_iter().chain([Condition::Online]) {
        if want.last() != Some(&c) {
            want.push(c);
        }
    }
    assert_eq!(seen, want);
    assert!(tmp.path().join("P01/models/individual.ron").exists());
    mbsc::learning::model_file::LearnedModel::load(&tmp.path().join("P01/models/individual.ron"))
        .unwrap();
    // The layout `mbsc study` writes: the introduction, the variant's session, the models.
    let p01 = tmp.path().join("P01");
    let intro = std::fs::read_to_string(p01.join("intro/trials.csv")).unwrap();
    assert!(intro.contains(",data,"), "{intro}");
    let session = std::fs::read_to_string(p01.join("nonlinear/trials.csv")).unwrap();
    for phase in [",block1,", ",block4,", ",online,"] {
        assert!(session.contains(phase), "{phase} in {session}");
        assert!(!intro.contains(phase), "{phase} in the introduction");
    }
    assert!(p01.join("participant.ron").exists());
    assert!(p01.join("models/general.ron").exists());
}
