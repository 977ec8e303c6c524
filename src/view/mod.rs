//! The window (feature `gui`): the world drawn to scale, the HUD, screenshots, the game loop.

pub mod game;
pub mod hud;
pub mod scene;
pub mod screenshot;
