//! The game as people use it: the main menu, free play and the protocol, pause, and the
//! gamepad's comings and goings. [`menu`] is the plain-Rust menu; [`plugin`] runs it (headless
//! too, so tests drive it with injected key and pad events); the window draws it (`view`).

pub mod menu;
pub mod options;
pub mod plugin;
