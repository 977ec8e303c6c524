//! Input: the human's command, written by whichever pilot flies (gamepad, keyboard or script).

pub mod gamepad;
pub mod impaired;
pub mod keyboard;
pub mod mapping;
pub mod pilot;
pub mod scripted;

use bevy::prelude::*;

/// Where the current command came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum InputSource {
    #[default]
    None,
    Gamepad,
    Keyboard,
    Script,
}

/// The human's command `u_h = [main, side]`, each in [-1, 1]: every pilot writes it, the
/// allocation reads it.
#[derive(Resource, Debug, Clone, Copy, PartialEq, Default)]
pub struct PilotCommand {
    pub u: [f64; 2],
    pub source: InputSource,
}

impl PilotCommand {
    /// Store a command, clamped to [-1, 1] with NaN read as 0.
    pub fn set(&mut self, u: [f64; 2], source: InputSource) {
        let clean = |v: f64| {
            if v.is_finite() {
                v.clamp(-1.0, 1.0)
            } else {
                0.0
            }
        };
        self.u = [clean(u[0]), clean(u[1])];
        self.source = source;
    }
}
