//! The window (feature `gui`): the frame (cameras, side panels, [`layout`]), the world drawn to
//! scale with smooth motion and flames, the HUD, the menus, the experimenter overlay, effects,
//! resting when idle, screenshots, the game loop, and replay. UI: Bevy UI (see the README for
//! why).

pub mod bars;
pub mod edge_marker;
pub mod effects;
pub mod flames;
pub mod frame;
pub mod frame_stats;
pub mod hud;
pub mod idle;
pub mod layout;
pub mod motion;
pub mod notice;
pub mod overlay;
pub mod play_app;
pub mod replay;
pub mod scene;
pub mod screens;
pub mod screenshot;
pub mod window;
