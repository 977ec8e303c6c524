//! Analysis of study logs (SPEC 9): plain-Rust statistics and the ergodic metric, the figures,
//! and `mbsc report`. It flies nothing: the studies it reads come from `study`, `compare`,
//! `power` and `calibrate`.

pub(crate) mod ergodic;
pub(crate) mod plots;
pub(crate) mod report;
pub(crate) mod stats;
pub(crate) mod targets;
