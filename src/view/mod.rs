//! The window (feature `gui`): the world drawn to scale, the HUD, the menus, the experimenter
//! overlay, effects, screenshots, the game loop. UI: Bevy UI (see the README for why).

pub mod effects;
pub mod game;
pub mod hud;
pub mod menu;
pub mod overlay;
pub mod scene;
pub mod screenshot;
