//! mbsc: model-based shared control of a simulated lunar lander.
//!
//! The folders follow a control tick: [`input`] -> [`autonomy`] -> [`allocation`] ->
//! [`physics`] -> learning -> [`bookkeeping`]; [`schedule`] declares that order once. Plain-Rust
//! modules (`physics::lander`, `input::pilot`, `input::mapping`, `bookkeeping::outcome`,
//! `bookkeeping::log`) hold the math and are tested alone; thin Bevy plugins wrap them.

pub mod allocation;
pub mod app;
pub mod autonomy;
pub mod bookkeeping;
pub mod cli;
pub mod condition;
pub mod config;
pub mod input;
pub mod physics;
pub mod schedule;
pub mod seed;
#[cfg(feature = "gui")]
pub mod view;
