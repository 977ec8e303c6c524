//! All integration tests in one binary, so Bevy links once.

mod arrivals;
mod calibrate;
mod cli;
mod common;
mod compare;
mod determinism;
mod drive;
mod gamepad;
mod lab;
mod menu;
mod outcomes;
mod physics;
mod power;
mod recording;
mod rehearse;
mod report;
mod schedule;
mod serve;
mod shards;
mod shared;
mod study;
