//! `mbsc play`: the game in a window.

use super::hud::HudPlugin;
use super::scene::ScenePlugin;
use super::screenshot::ScreenshotPlugin;
use crate::app::{self, CorePlugin};
use crate::bookkeeping::log::RunWriter;
use crate::bookkeeping::trial::RunLog;
use crate::cli::{PlayArgs, load_scene};
use crate::input::pilot::scripted_pilot;
use bevy::prelude::*;
use bevy::window::WindowResolution;
use std::path::Path;

/// Open the window and play until it closes.
pub fn run(a: PlayArgs) -> Result<(), String> {
    let scene = load_scene(a.scene.as_ref())?;
    let spec = a.shared.spec(scene.clone(), a.seed, None)?;
    // A screenshot wants flames: without a chosen pilot the expert flies it.
    let pilot_name = a
        .pilot
        .clone()
        .or_else(|| a.screenshot.as_ref().map(|_| "expert".to_string()));
    let pilot = pilot_name
        .as_deref()
        .map(|n| scripted_pilot(n, &scene))
        .transpose()?;
    let writer = match (&a.out, &a.screenshot) {
        (Some(dir), _) => Some(RunWriter::create(dir)?),
        (None, None) => Some(RunWriter::create_timestamped(Path::new("runs"), "play")?),
        (None, Some(_)) => None,
    };
    if let Some(w) = &writer {
        println!("mbsc: recording this session in {}", w.dir().display());
    }
    let ticks_per_second = scene.timing.ticks_per_second;
    let mut game = App::new();
    game.add_plugins(DefaultPlugins.set(WindowPlugin {
        primary_window: Some(Window {
            title: "mbsc: model-based shared control".into(),
            resolution: WindowResolution::new(1280, 720),
            ..default()
        }),
        ..default()
    }))
    .add_plugins(CorePlugin { spec })
    .add_plugins((ScenePlugin, HudPlugin))
    .insert_resource(Time::<Fixed>::from_hz(ticks_per_second));
    if let Some(path) = &a.screenshot {
        game.add_plugins(ScreenshotPlugin {
            path: path.clone(),
            frames: a.frames,
        });
    }
    game.world_mut().resource_mut::<RunLog>().pilot = "human".into();
    if let Some(p) = pilot {
        app::set_pilot(&mut game, p);
    }
    if let Some(w) = writer {
        app::set_writer(&mut game, w);
    }
    let error = game.world().resource::<RunLog>().error.clone();
    let exit = game.run();
    if let Some(e) = error.lock().ok().and_then(|e| e.clone()) {
        return Err(e);
    }
    match exit {
        AppExit::Success => Ok(()),
        AppExit::Error(code) => Err(format!("the game stopped with code {code}")),
    }
}
