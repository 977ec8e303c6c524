//! The game as people use it: the main menu, free play and the protocol, pause, and the
//! gamepad's comings and goings. [`menu_model`] is the plain-Rust menu; one file per screen runs it
//! (headless too, so tests drive it with injected key and pad events): [`main_menu`], [`play`]
//! and [`pause`]; the window draws them (`view`).
//!
//! `Screen::Menu` (ticks stopped) -> Start -> `Screen::Playing` (ticks run) <-> `Screen::Paused`
//! (Esc or the pad's Start; also when the driving pad is unplugged, until one is plugged back).
//! Every start records under the participant's folder in the layout `mbsc study` writes
//! ([`recording`]); protocol mode runs the protocol follower and saves the Individual model in
//! the participant's `models/`. A participant's page reloaded mid-part goes on where the
//! protocol stands on the server ([`going_on`]).

pub mod going_on;
pub(crate) mod held;
pub mod interlude;
pub mod latin_row;
pub mod main_menu;
pub mod menu_model;
pub mod notice;
pub mod options;
pub mod pause;
pub(crate) mod play;
pub mod playhead;
pub mod recording;

use crate::schedule::{FrameSet, Tick};
use crate::study::follower::ProtocolFollowerPlugin;
use bevy::prelude::*;
use menu_model::Mode;
use std::path::PathBuf;

/// Which screen the game shows.
#[derive(States, Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Screen {
    #[default]
    Menu,
    Playing,
    Paused,
    /// A notice between screens (the task before training, the end of a protocol).
    Notice,
}

/// The running session.
#[derive(Resource, Debug, Clone, Default)]
pub struct Session {
    pub participant: String,
    pub mode: Option<Mode>,
    /// Where this session records (None: not recording).
    pub dir: Option<PathBuf>,
    /// Sessions started so far in this run of the game (each free play gets new seeds).
    pub starts: u32,
    /// The game's `--seed` (the run seed before the first start).
    pub game_seed: Option<u64>,
    /// The participant and variant whose interrupted recording the menu just offered to
    /// restart: "Run protocol" again for them restarts it.
    pub restart_offered: Option<(String, crate::config::Variant)>,
    /// The protocol phase the participant was last told of (a change gets a notice).
    pub announced: Option<crate::state::Phase>,
}

/// The game as a participant's web page (`view::web`): the protocol and nothing of the
/// experimenter's. No menu and no way back to it (the notices and the pause screen offer none),
/// no free play, no experimenter overlay; an interrupted recording is set aside and restarted
/// without the menu's offer; the participant is not named on screen (their ID is the
/// platform's); the end screen ends the page.
#[derive(Resource, Debug, Clone, Copy, Default)]
pub struct ParticipantPage;

/// Where sessions are recorded (`sessions/`, or `mbsc play --out`), and whether to record.
#[derive(Resource, Debug, Clone)]
pub struct SessionRoot {
    pub root: PathBuf,
    pub record: bool,
}

/// The screens, their resources, and the protocol follower.
pub struct SessionPlugin {
    pub start: Screen,
    pub root: SessionRoot,
}

impl Plugin for SessionPlugin {
    fn build(&self, app: &mut App) {
        app.insert_state(self.start)
            .init_resource::<Session>()
            .insert_resource(self.root.clone())
            .add_plugins((
                main_menu::MainMenuPlugin,
                play::PlayPlugin,
                pause::PausePlugin,
                ProtocolFollowerPlugin,
                recording::RecordingPlugin,
                notice::NoticePlugin,
                interlude::InterludePlugin,
            ))
            .init_resource::<held::HeldAcross>()
            .add_systems(Update, held::forget_released.in_set(FrameSet::HeldKeys))
            // Keys held as a menu, pause or notice opens are ignored there until released.
            .add_systems(OnEnter(Screen::Menu), held::note_held)
            .add_systems(OnEnter(Screen::Paused), held::note_held)
            .add_systems(OnEnter(Screen::Notice), held::note_held)
            // Ticks run only in play (the menu, pause and notices stop them, physics included),
            // and not while the last outcome shows between two trials.
            .configure_sets(
                FixedUpdate,
                Tick.run_if(in_state(Screen::Playing).and_then(interlude::over)),
            );
    }
}
