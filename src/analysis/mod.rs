//! Analysis of study logs (SPEC 9): plain-Rust statistics and the ergodic metric, the figures,
//! `mbsc report`, `mbsc power`, and `mbsc compare`'s table.

pub mod calibrate;
pub mod compare;
pub mod ergodic;
pub mod plots;
pub mod power;
pub mod report;
pub mod stats;
pub mod targets;
