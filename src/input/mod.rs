//! Input: the human's command, written by whichever pilot flies (gamepad, keyboard or script).

pub mod gamepad;
pub mod impaired;
pub mod keyboard;
pub mod mapping;
pub mod operator;
pub mod pilot;
pub mod roster;
pub mod scripted;
