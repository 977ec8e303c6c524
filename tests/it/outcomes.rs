//! Each outcome of SPEC section 3, reached by a scripted flight.

use crate::common::*;
use mbsc::app;
use mbsc::state::Outcome;

fn first_outcome(scene: mbsc::config::SceneConfig, pilot: ScriptedPilot) -> Outcome {
    let mut app = app_with_pilot(scene, 11, 1, pilot);
    let report = app::run_to_end(&mut app, 20_000).unwrap();
    assert_eq!(report.trials, 1);
    *report.counts.keys().next().unwrap()
}

#[test]
fn expert_succeeds() {
    assert_eq!(
        first_outcome(mbsc::config::SceneConfig::default(), ScriptedPilot::Expert),
        Outcome::Success
    );
}

#[test]
fn upside_down_hull_crashes() {
    assert_eq!(
        first_outcome(calm_scene(), ScriptedPilot::Flip),
        Outcome::Crash
    );
}

#[test]
fn soft_drop_touches_with_the_legs() {
    let mut scene = calm_scene();
    scene.start.position = (10.0, 5.0);
    assert_eq!(
        first_outcome(scene, ScriptedPilot::Idle),
        Outcome::LegContact
    );
}

#[test]
fn drifting_left_leaves_the_world() {
    assert_eq!(
        first_outcome(mbsc::config::SceneConfig::default(), ScriptedPilot::Drift),
        Outcome::OutOfBounds
    );
}

#[test]
fn hovering_above_the_goal_times_out() {
    let mut scene = mbsc::config::SceneConfig::default();
    scene.trial.timeout_ticks = Some(300);
    let mut app = app_with_pilot(scene, 11, 2, ScriptedPilot::Hover);
    let report = app::run_to_end(&mut app, 20_000).unwrap();
    assert_eq!(report.count(Outcome::Timeout), 2);
    assert_eq!(report.ticks, 600);
}

#[test]
fn the_expert_lands_every_one_of_fifty_trials() {
    // The README's claim: 50 of 50 at seed 1.
    let mut app = app_with_pilot(
        mbsc::config::SceneConfig::default(),
        1,
        50,
        ScriptedPilot::Expert,
    );
    let report = app::run_to_end(&mut app, 1_000_000).unwrap();
    assert_eq!(report.count(Outcome::Success), 50, "{}", report.summary());
}
