//! `mbsc play`: the game in a window.
//!
//! Without `--pilot` the game opens on the main menu; the participant's sessions are recorded
//! under `sessions/<ID>/` (or `--out` for the first one). With `--pilot NAME` a scripted pilot
//! flies right away, recorded under `runs/play-<stamp>/` (or `--out`); with `--pilot NAME
//! --screen menu` the menu opens and the pilot flies the sessions it starts. `--screenshot FILE
//! --screen menu|play|overlay` renders a few frames of that screen, saves it and exits.
use crate::error::{Error, Result};

use super::effects::EffectsPlugin;
use super::hud::HudPlugin;
use super::idle::IdlePlugin;
use super::notice::NoticeViewPlugin;
use super::overlay::OverlayPlugin;
use super::screens::MenuViewPlugin;
use super::window::WorldViewPlugin;
use crate::app::{self, CorePlugin};
use crate::bookkeeping::trial::RunLog;
use crate::bookkeeping::writer::RunWriter;
use crate::input::roster::{PilotChoice, ScriptedPilot};
use crate::session::options::{GameOptions, StartScreen};
use crate::session::pause::PauseMenu;
use crate::session::play::PlayToggles;
use crate::session::{Screen, SessionPlugin, SessionRoot};
use bevy::prelude::*;
use std::path::{Path, PathBuf};

/// Where participants' sessions are recorded.
pub(crate) const SESSIONS_DIR: &str = "sessions";

#[cfg(feature = "gui")]
/// The screen to open (and shoot), and the state the game starts in.
fn start_screen(a: &GameOptions) -> Result<(StartScreen, Screen)> {
    let screen = a
        .screen
        .unwrap_or(if a.screenshot.is_some() || a.pilot.is_some() {
            StartScreen::Play
        } else {
            StartScreen::Menu
        });
    // `--screen menu --pilot NAME`: the menu, and the scripted pilot flies the sessions it
    // starts (a demonstration, or a lab's day walked through with simulated people).
    let start = match screen {
        StartScreen::Menu => Screen::Menu,
        _ => Screen::Playing,
    };
    Ok((screen, start))
}

#[cfg(feature = "gui")]
/// Where the game records: a scripted or direct start right away (its writer), the menu per
/// participant under the sessions root; a screenshot records nothing.
fn recording(
    out: &Option<PathBuf>,
    screenshot: &Option<PathBuf>,
    direct: bool,
) -> Result<(Option<RunWriter>, SessionRoot)> {
    let writer = match (direct, out, screenshot) {
        (_, _, Some(_)) => None,
        (true, Some(dir), None) => Some(RunWriter::create_for_person(dir)?),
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

#[cfg(feature = "gui")]
/// Open the window and play until it closes.
pub(crate) fn run(a: GameOptions) -> Result<()> {
    // Before anything is recorded: a start that cannot open the window leaves no folder.
    super::window::ready()?;
    super::screenshot::refuse_existing(a.screenshot.as_ref())?;
    let (screen, start) = start_screen(&a)?;
    let scene = a.spec.scene.clone();
    let mut spec = a.spec;
    // The menu offers every condition whose model exists: add the shipped ones.
    spec.models = spec.models.with_shipped(&scene)?;
    // Which model file each condition flies with (the menu's experimenter sees "General yes";
    // the terminal names the file).
    for c in <crate::config::Condition as strum::VariantArray>::VARIANTS {
        if let Some(origin) = spec.models.origin(*c) {
            println!("mbsc: models: {c} from {origin}");
        }
    }
    // In a screenshot of play, the expert flies (for flames); a scripted pilot flies when asked.
    let pilot_choice = a.pilot.or_else(|| {
        (a.screenshot.is_some() && start == Screen::Playing)
            .then_some(PilotChoice::Scripted(ScriptedPilot::Expert))
    });
    let pilot = pilot_choice
        .map(|c| crate::study::participant::chosen_pilot(c, &scene, spec.seed))
        .transpose()?;
    let (writer, root) = recording(&a.out, &a.screenshot, start == Screen::Playing)?;
    let window = super::window::window_app("mbsc: model-based shared control", a.window);
    let mut game = game_app(window, spec, start, root);
    if screen == StartScreen::Overlay {
        game.insert_resource(PlayToggles {
            overlay: true,
            trail: true,
        });
    }
    let shots = Shots {
        screenshot: a.screenshot,
        frames: a.frames,
        frame_stats: a.frame_stats,
    };
    finish_and_run(game, shots, screen, pilot, writer, &scene)
}

/// The game in `app` (a window's or a page's): the core, the session's screens and the view.
pub(crate) fn game_app(mut game: App, spec: app::RunSpec, start: Screen, root: SessionRoot) -> App {
    let ticks_per_second = spec.scene.timing.ticks_per_second;
    game.add_plugins(CorePlugin {
        scene: spec.scene.clone(),
        lander: Some(spec),
    })
    .add_plugins(SessionPlugin { start, root })
    // The view draws the bodies from their transforms.
    .add_plugins(crate::physics::rapier::BodyWritebackPlugin)
    .add_plugins((
        WorldViewPlugin,
        HudPlugin,
        MenuViewPlugin,
        NoticeViewPlugin,
        OverlayPlugin,
        EffectsPlugin,
        IdlePlugin,
        super::edge_marker::EdgeMarkerPlugin,
        super::screenshot::ScreenshotKeyPlugin,
    ))
    .insert_resource(Time::<Fixed>::from_hz(ticks_per_second));
    game
}

/// What a start shoots and measures (from [`GameOptions`]).
#[cfg(feature = "gui")]
struct Shots {
    screenshot: Option<PathBuf>,
    frames: u32,
    frame_stats: bool,
}

/// A start's last pieces (the pause screen, the screenshot, the pilot and writer), then play
/// until the window closes.
#[cfg(feature = "gui")]
fn finish_and_run(
    mut game: App,
    a: Shots,
    screen: StartScreen,
    pilot: Option<Box<dyn crate::input::pilot::Pilot>>,
    writer: Option<RunWriter>,
    scene: &crate::config::SceneConfig,
) -> Result<()> {
    if screen == StartScreen::Pause {
        // Fly two thirds of the frames, then open the pause menu as Esc would.
        let at = (a.frames * 2 / 3).max(1);
        game.add_systems(
            Update,
            (move |mut seen: Local<u32>,
                   mut pause: ResMut<PauseMenu>,
                   mut next: ResMut<NextState<Screen>>| {
                *seen += 1;
                if *seen == at {
                    *pause = PauseMenu::default();
                    next.set(Screen::Paused);
                }
            })
            .in_set(crate::schedule::FrameSet::Screens),
        );
    }
    super::screenshot::shoot(&mut game, a.screenshot.as_ref(), a.frames);
    if a.frame_stats {
        game.add_plugins(super::frame_stats::FrameStatsPlugin);
    }
    {
        let mut log = crate::lander::get_mut::<RunLog>(game.world_mut());
        log.pilot = "human".into();
        log.settings = Some(crate::bookkeeping::log::InputRecord::of(&scene.input));
    }
    if let Some(p) = pilot {
        app::set_pilot(&mut game, p);
    }
    if let Some(w) = writer {
        app::set_writer(&mut game, w);
    }
    let error = crate::lander::get::<RunLog>(game.world()).error.clone();
    let exit = game.run();
    if let Some(e) = error.lock().ok().and_then(|e| e.clone()) {
        return Err(Error::stopped(e));
    }
    match exit {
        AppExit::Success => Ok(()),
        // Ctrl-C, SIGTERM or SIGHUP: the trial in flight was recorded as aborted.
        AppExit::Error(code) if code.get() == 130 => Err(Error::stopped(
            "stopped by a signal; the trial in flight was recorded as aborted",
        )),
        // A render error (a lost window surface, a killed X client, a GPU reset) quits Bevy with
        // code 1 after the tick's exit systems ran; the RunLog's drop recorded the trial.
        AppExit::Error(code) => Err(Error::stopped(format!(
            "the game stopped with Bevy's exit code {code} (a render error: the window or its surface was lost); the trial in flight was recorded as aborted"
        ))),
    }
}
