//! The window (feature `gui`): the frame (cameras, side panels, [`layout`]), the world drawn to
//! scale with smooth motion and flames, the HUD, the menus, the experimenter overlay, effects,
//! resting when idle, screenshots, the game loop, and replay. UI: Bevy UI (see the README for
//! why).

pub(crate) mod bars;
pub(crate) mod edge_marker;
pub(crate) mod effects;
pub(crate) mod flames;
pub(crate) mod frame;
pub(crate) mod frame_stats;
pub(crate) mod hud;
pub(crate) mod idle;
pub(crate) mod layout;
pub(crate) mod motion;
pub(crate) mod notice;
pub(crate) mod overlay;
pub(crate) mod play_app;
#[cfg(feature = "gui")]
pub(crate) mod replay;
pub(crate) mod scene;
pub(crate) mod screens;
pub(crate) mod screenshot;
#[cfg(feature = "web")]
pub mod web;
pub(crate) mod window;
