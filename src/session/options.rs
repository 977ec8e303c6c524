//! What `mbsc play` was asked for, as a typed value: the command line builds it, the window
//! (`view::play_app`) runs it.

use crate::app::RunSpec;
use std::path::PathBuf;

/// The screen the game opens on (and shoots, with a screenshot).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum StartScreen {
    /// The main menu.
    Menu,
    /// Play, a trial under way.
    Play,
    /// Play with the experimenter overlay and the trail on.
    Overlay,
    /// Play, then the pause menu.
    Pause,
}

/// Everything the game needs to start.
pub struct GameOptions {
    /// Scene, seed, condition, variant and models.
    pub spec: RunSpec,
    /// A scripted pilot flies instead of the pad and keys (`expert`, `participant-K`, ...).
    pub pilot: Option<crate::input::roster::PilotChoice>,
    /// Render `frames` frames, save the screenshot here and exit.
    pub screenshot: Option<PathBuf>,
    pub frames: u32,
    /// The screen to open; `None`: the menu, or play when a screenshot or a pilot is asked for.
    pub screen: Option<StartScreen>,
    /// Window size in logical pixels.
    pub window: (u32, u32),
    /// Folder for the session's logs (default: a new folder).
    pub out: Option<PathBuf>,
    /// Print the frame times when the game ends.
    pub frame_stats: bool,
}
