//! Analysis of study logs (SPEC 9): plain-Rust statistics and the ergodic metric, the figures,
//! `mbsc report`, and `mbsc compare`'s table. It flies nothing: the studies it reads come from
//! `study` and the sweeps of `sweep`.

pub(crate) mod rule_comparison;
pub(crate) mod ergodic;
pub(crate) mod plots;
pub(crate) mod report;
pub(crate) mod stats;
pub(crate) mod targets;
