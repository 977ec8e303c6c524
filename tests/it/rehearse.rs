//! `mbsc rehearse` records what the game's menu records when a participant runs the protocol
//! with the same scripted pilot and seed, and never records over a participant.

use crate::common::{mbsc, tree};
use crate::drive::{go_to, menu_app_with, past_phase_notices, press, screen, set_participant};
use bevy::prelude::*;
use mbsc::bookkeeping::trial::RunLog;
use mbsc::input::roster::{PilotChoice, ScriptedPilot};
use mbsc::session::Screen;
use mbsc::session::menu_model::Item;
use mbsc::state::Phase;

/// The recorded runs and fitted models of a participant's folder (participant.ron names the
/// folder it was written in, so it is left out).
fn recorded(dir: &std::path::Path) -> std::collections::BTreeMap<String, Vec<u8>> {
    let mut t = tree(dir);
    t.retain(|name, _| name.ends_with(".csv") || name.starts_with("models"));
    t
}

#[test]
fn a_rehearsal_records_what_the_menus_run_protocol_records() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = crate::common::one_per_block();
    let scene_file = tmp.path().join("short.ron");
    std::fs::write(&scene_file, scene.to_ron_string()).unwrap();
    let by_cli = tmp.path().join("cli");
    let (code, out, err) = mbsc(&[
        "rehearse",
        "--participant",
        "R7",
        "--pilot",
        "expert",
        "--scene",
        scene_file.to_str().unwrap(),
        "--seed",
        "1",
        "--out",
        by_cli.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("R7's protocol"), "{out}");

    // The same participant through the menu, by key presses (the menu tests' App has seed 1).
    let by_menu = tmp.path().join("menu");
    let mut a = menu_app_with(&by_menu, scene.clone());
    set_participant(&mut a, "R7");
    let pilot = mbsc::study::participant::chosen_pilot(
        PilotChoice::Scripted(ScriptedPilot::Expert),
        &scene,
        1,
    )
    .unwrap();
    mbsc::app::set_pilot(&mut a, pilot);
    go_to(&mut a, Item::Protocol);
    press(&mut a, KeyCode::Enter, 1);
    for _ in 0..1_000_000 {
        past_phase_notices(&mut a);
        if mbsc::lander::get::<RunLog>(a.world()).phase == Some(Phase::Finished)
            && screen(&a) == Screen::Notice
        {
            break;
        }
        a.update();
    }
    assert_eq!(screen(&a), Screen::Notice, "the menu's protocol finished");

    let (cli, menu) = (recorded(&by_cli.join("R7")), recorded(&by_menu.join("R7")));
    assert!(
        cli.contains_key("intro/trials.csv") && cli.contains_key("nonlinear/steps.csv"),
        "{:?}",
        cli.keys()
    );
    assert!(
        cli.keys().any(|k| k.starts_with("models/individual")),
        "{:?}",
        cli.keys()
    );
    assert_eq!(
        cli.keys().collect::<Vec<_>>(),
        menu.keys().collect::<Vec<_>>()
    );
    for (name, bytes) in &cli {
        assert!(
            bytes == &menu[name],
            "{name} differs between the rehearsal and the menu"
        );
    }

    // A second rehearsal into the same folder is refused, and the first is untouched.
    let (code, _, err) = mbsc(&[
        "rehearse",
        "--participant",
        "R7",
        "--scene",
        scene_file.to_str().unwrap(),
        "--out",
        by_cli.to_str().unwrap(),
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("already holds R7's recording"), "{err}");
    assert_eq!(recorded(&by_cli.join("R7")), cli);
}
