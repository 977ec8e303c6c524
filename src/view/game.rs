//! `mbsc play`: the game in a window.
//!
//! Without `--pilot` the game opens on the main menu; the participant's sessions are recorded
//! under `sessions/<ID>/` (or `--out` for the first one). With `--pilot NAME` a scripted pilot
//! flies right away, recorded under `runs/play-<stamp>/` (or `--out`). `--screenshot FILE
//! --screen menu|play|overlay` renders a few frames of that screen, saves it and exits.

use super::bars::BarsPlugin;
use super::effects::EffectsPlugin;
use super::flames::FlamesPlugin;
use super::frame::FramePlugin;
use super::hud::HudPlugin;
use super::idle::{IdlePlugin, KeepAwake};
use super::menu::MenuViewPlugin;
use super::motion::MotionPlugin;
use super::overlay::OverlayPlugin;
use super::scene::ScenePlugin;
use super::screenshot::ScreenshotPlugin;
use crate::app::{self, CorePlugin};
use crate::bookkeeping::log::RunWriter;
use crate::bookkeeping::trial::RunLog;
use crate::session::options::{GameOptions, StartScreen};
use crate::session::pause::PauseMenu;
use crate::session::play::PlayToggles;
use crate::session::{Screen, SessionPlugin, SessionRoot};
use bevy::prelude::*;
use bevy::window::WindowResolution;
use std::path::{Path, PathBuf};

/// Where participants' sessions are recorded.
pub const SESSIONS_DIR: &str = "sessions";

/// What to tell someone whose machine cannot open the window.
const HOW_TO_RUN_HEADLESS: &str = "on a machine without a display or GPU, install xvfb and mesa-vulkan-drivers (software Vulkan) and run it under a virtual display: xvfb-run -a mbsc play";

/// Refuses to start without a display, and turns the renderer's and the windowing system's
/// panics (no GPU, no Vulkan driver, a display that cannot be opened) into one line and exit
/// code 2.
pub fn check_display() -> Result<(), String> {
    if cfg!(target_os = "linux") && std::env::var_os("DISPLAY").is_none_or(|d| d.is_empty()) {
        return Err(format!(
            "no display to open the window on (DISPLAY is not set); {HOW_TO_RUN_HEADLESS}"
        ));
    }
    let previous = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let msg = info
            .payload()
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| info.payload().downcast_ref::<&str>().copied())
            .unwrap_or("");
        let what = if msg.contains("Unable to find a GPU") || msg.contains("adapter") {
            Some("no GPU or Vulkan driver was found")
        } else if msg.contains("display")
            || msg.contains("Display")
            || msg.contains("event loop")
            || msg.contains("EventLoop")
        {
            Some("the display could not be opened")
        } else {
            None
        };
        match what {
            Some(w) => {
                eprintln!("mbsc: error: {w}; {HOW_TO_RUN_HEADLESS}");
                std::process::exit(2);
            }
            None => previous(info),
        }
    }));
    Ok(())
}

/// Ctrl-C, SIGTERM and SIGHUP end the game through `AppExit` (Bevy's own handler), so the trial
/// in flight is recorded as `aborted`. Installed here, over any inherited disposition: a game
/// started in the background of a script inherits an ignored SIGINT, and Bevy's handler then
/// refuses to install at all, SIGTERM included.
pub fn stop_on_signals() {
    if let Err(e) = ctrlc::set_handler(bevy::app::TerminalCtrlCHandlerPlugin::gracefully_exit) {
        warn!("Ctrl-C and SIGTERM will stop the game without recording the trial in flight: {e}");
    }
}

/// The screen to open (and shoot), and the state the game starts in.
fn start_screen(a: &GameOptions) -> Result<(StartScreen, Screen), String> {
    let screen = a
        .screen
        .unwrap_or(if a.screenshot.is_some() || a.pilot.is_some() {
            StartScreen::Play
        } else {
            StartScreen::Menu
        });
    let start = match (screen, &a.pilot) {
        (StartScreen::Menu, None) => Screen::Menu,
        (StartScreen::Menu, Some(_)) => {
            return Err("--screen menu shows the menu; it takes no --pilot".into());
        }
        _ => Screen::Playing,
    };
    Ok((screen, start))
}

/// Where the game records: a scripted or direct start right away (its writer), the menu per
/// participant under the sessions root; a screenshot records nothing.
fn recording(
    out: &Option<PathBuf>,
    screenshot: &Option<PathBuf>,
    direct: bool,
) -> Result<(Option<RunWriter>, SessionRoot), String> {
    let writer = match (direct, out, screenshot) {
        (_, _, Some(_)) => None,
        (true, Some(dir), None) => Some(RunWriter::create(dir)?),
        (true, None, None) => Some(RunWriter::create_timestamped(Path::new("runs"), "play")?),
        (false, _, None) => None,
    };
    if let Some(w) = &writer {
        println!("mbsc: recording this session in {}", w.dir().display());
    }
    let root = SessionRoot {
        root: match (out, direct) {
            (Some(dir), false) => dir.clone(),
            _ => PathBuf::from(SESSIONS_DIR),
        },
        record: screenshot.is_none() && !direct,
    };
    Ok((writer, root))
}

/// Open the window and play until it closes.
pub fn run(a: GameOptions) -> Result<(), String> {
    // Before anything is recorded: a start that cannot open the window leaves no folder.
    check_display()?;
    let (screen, start) = start_screen(&a)?;
    let scene = a.spec.scene.clone();
    let mut spec = a.spec;
    // The menu offers every condition whose model exists: add the shipped ones.
    spec.models = spec.models.with_shipped(&scene)?;
    if let Some(p) = a.screenshot.as_ref().filter(|p| p.exists()) {
        // The plugin knows the shot is saved when the file appears; and nothing is written over.
        return Err(format!(
            "{} exists; the screenshot is never written over it (remove it or pick another name)",
            p.display()
        ));
    }
    // In a screenshot of play, the expert flies (for flames); a scripted pilot flies when asked.
    let pilot_name = a.pilot.clone().or_else(|| {
        (a.screenshot.is_some() && start == Screen::Playing).then(|| "expert".to_string())
    });
    let pilot = pilot_name
        .as_deref()
        .map(|n| crate::study::participant::named_pilot(n, &scene, spec.seed))
        .transpose()?;
    let (writer, root) = recording(&a.out, &a.screenshot, start == Screen::Playing)?;
    stop_on_signals();
    let (width, height) = a.window;
    let ticks_per_second = scene.timing.ticks_per_second;
    let mut game = App::new();
    game.add_plugins(DefaultPlugins.set(WindowPlugin {
        primary_window: Some(Window {
            title: "mbsc: model-based shared control".into(),
            resolution: WindowResolution::new(width, height),
            resize_constraints: bevy::window::WindowResizeConstraints {
                min_width: 800.0,
                min_height: 600.0,
                ..default()
            },
            ..default()
        }),
        ..default()
    }))
    .add_plugins(CorePlugin { spec })
    .add_plugins(SessionPlugin { start, root })
    .add_plugins((
        FramePlugin,
        ScenePlugin,
        MotionPlugin,
        FlamesPlugin,
        BarsPlugin,
        HudPlugin,
        MenuViewPlugin,
        OverlayPlugin,
        EffectsPlugin,
        IdlePlugin,
    ))
    .insert_resource(Time::<Fixed>::from_hz(ticks_per_second));
    if screen == StartScreen::Overlay {
        game.insert_resource(PlayToggles {
            overlay: true,
            trail: true,
        });
    }
    if screen == StartScreen::Pause {
        // Fly two thirds of the frames, then open the pause menu as Esc would.
        let at = (a.frames * 2 / 3).max(1);
        game.add_systems(
            Update,
            move |mut seen: Local<u32>,
                  mut pause: ResMut<PauseMenu>,
                  mut next: ResMut<NextState<Screen>>| {
                *seen += 1;
                if *seen == at {
                    *pause = PauseMenu::default();
                    next.set(Screen::Paused);
                }
            },
        );
    }
    if let Some(path) = &a.screenshot {
        game.insert_resource(KeepAwake);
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
        // Ctrl-C, SIGTERM or SIGHUP: the trial in flight was recorded as aborted.
        AppExit::Error(code) if code.get() == 130 => {
            Err("stopped by a signal; the trial in flight was recorded as aborted".into())
        }
        AppExit::Error(code) => Err(format!("the game stopped with code {code}")),
    }
}
