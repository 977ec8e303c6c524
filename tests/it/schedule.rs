//! The tick declares the order of every pair of systems that touch the same data: Bevy's
//! ambiguity detection, as an error, finds no unordered conflicting pair in `FixedUpdate`, in
//! the study's App (the protocol follower) or the game's (the session's recording and menus).
//! So no build, executor, plugin set or registration order can reorder a tick.

use bevy::ecs::schedule::{LogLevel, ScheduleBuildSettings};
use bevy::prelude::*;
use mbsc::app::{self, RunSpec};
use mbsc::condition::library::ModelLibrary;
use mbsc::config::SceneConfig;
use mbsc::session::{Screen, SessionPlugin, SessionRoot};
use mbsc::study::follower::ProtocolFollowerPlugin;

fn strict(a: &mut App) {
    a.edit_schedule(FixedUpdate, |s| {
        s.set_build_settings(ScheduleBuildSettings {
            ambiguity_detection: LogLevel::Error,
            ..default()
        });
    });
}

/// The conflicting unordered pairs in `FixedUpdate`, by name (empty when there are none).
fn fixed_update_ambiguities(a: &mut App) -> String {
    a.world_mut()
        .schedule_scope(FixedUpdate, |world, schedule| {
            match schedule.initialize(world) {
                Ok(_) => String::new(),
                Err(e) => e.to_string(schedule.graph(), world),
            }
        })
}

#[test]
fn the_study_tick_has_no_unordered_conflicting_pair() {
    let spec = RunSpec::new(SceneConfig::default(), 1, Some(1));
    let mut a = app::headless_app_with(&spec, |a| {
        a.add_plugins(ProtocolFollowerPlugin);
        strict(a);
    });
    let found = fixed_update_ambiguities(&mut a);
    assert!(found.is_empty(), "{found}");
}

#[test]
fn the_game_tick_has_no_unordered_conflicting_pair() {
    let dir = tempfile::tempdir().unwrap();
    let scene = SceneConfig::default();
    let mut spec = RunSpec::new(scene.clone(), 1, None);
    spec.models = ModelLibrary::shipped(&scene).unwrap();
    let root = dir.path().to_path_buf();
    let mut a = app::headless_app_with(&spec, |a| {
        a.add_plugins(SessionPlugin {
            start: Screen::Playing,
            root: SessionRoot { root, record: true },
        });
        strict(a);
    });
    let found = fixed_update_ambiguities(&mut a);
    assert!(found.is_empty(), "{found}");
}
