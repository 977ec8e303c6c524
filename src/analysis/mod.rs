//! Analysis of study logs (SPEC 9): plain-Rust statistics and the ergodic metric, the figures,
//! and `mbsc report`.

pub mod ergodic;
pub mod plots;
pub mod report;
pub mod stats;
