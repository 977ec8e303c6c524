//! Analysis of study logs (SPEC 9): plain-Rust statistics and the ergodic metric, the figures,
//! `mbsc report`, and `mbsc power`.

pub mod calibrate;
pub mod ergodic;
pub mod plots;
pub mod power;
pub mod report;
pub mod stats;
pub mod targets;
