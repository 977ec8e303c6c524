//! What the game and replay share to open their window: the checks before it opens (a
//! display, the signals that stop it), the window itself, and the world's drawing.
use crate::error::{Error, Result};

use super::bars::BarsPlugin;
use super::flames::FlamesPlugin;
use super::frame::FramePlugin;
use super::motion::MotionPlugin;
use super::scene::ScenePlugin;
use bevy::prelude::*;
use bevy::window::{WindowResizeConstraints, WindowResolution};

/// What to tell someone whose machine cannot open the window.
const HOW_TO_RUN_HEADLESS: &str = "on a machine without a display or GPU, install xvfb and mesa-vulkan-drivers (software Vulkan) and run it under a virtual display: xvfb-run -a mbsc play";

/// Refuses to start without a display, and turns the renderer's and the windowing system's
/// panics (no GPU, no Vulkan driver, a display that cannot be opened) into one line and exit
/// code 2.
pub(crate) fn check_display() -> Result<()> {
    if cfg!(target_os = "linux") && std::env::var_os("DISPLAY").is_none_or(|d| d.is_empty()) {
        return Err(Error::config(format!(
            "no display to open the window on (DISPLAY is not set); {HOW_TO_RUN_HEADLESS}"
        )));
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
#[cfg(feature = "gui")]
pub(crate) fn stop_on_signals() {
    if let Err(e) = ctrlc::set_handler(bevy::app::TerminalCtrlCHandlerPlugin::gracefully_exit) {
        warn!("Ctrl-C and SIGTERM will stop the game without recording the trial in flight: {e}");
    }
}

/// Both checks before a window opens: a display, and the signals recorded as `aborted`.
#[cfg(feature = "gui")]
pub(crate) fn ready() -> Result<()> {
    check_display()?;
    stop_on_signals();
    Ok(())
}

/// An App with Bevy's default plugins and a resizable `width` x `height` window.
pub(crate) fn window_app(title: &str, (width, height): (u32, u32)) -> App {
    app_in(Window {
        title: title.into(),
        resolution: WindowResolution::new(width, height),
        resize_constraints: WindowResizeConstraints {
            min_width: 800.0,
            min_height: 600.0,
            ..default()
        },
        ..default()
    })
}

/// An App with Bevy's default plugins drawing into `window` (a window, or a page's canvas).
pub(crate) fn app_in(window: Window) -> App {
    let mut app = App::new();
    app.add_plugins(DefaultPlugins.set(WindowPlugin {
        primary_window: Some(window),
        ..default()
    }));
    app
}

/// The world as the game and replay draw it: the frame and panels, the scene, smooth motion,
/// flames, and the bars.
pub(crate) struct WorldViewPlugin;

impl Plugin for WorldViewPlugin {
    fn build(&self, app: &mut App) {
        app.add_plugins((
            FramePlugin,
            ScenePlugin,
            MotionPlugin,
            FlamesPlugin,
            BarsPlugin,
        ));
    }
}
