//! Autonomy: what the planner (SAC or LQR on the learned Koopman model) would do.
//!
//! Plain Rust: [`state_space`] (the model as `z' = A z + B(x) u`), [`cost`] (SPEC 6's
//! settings), [`sac`], [`sac_classic`], [`lqr`], [`planner`] (model + planner + hand-over),
//! [`alone`] (the planner as a pilot: the autonomy flying by itself, a baseline).
//! The Bevy side, [`planning`], runs the active planner in the tick's `Autonomy` set; under User
//! Only nothing runs and [`AutonomyCommand`] stays `None`.

pub(crate) mod alone;
pub(crate) mod cost;
pub(crate) mod horizon;
pub(crate) mod lqr;
pub(crate) mod planner;
pub(crate) mod planning;
pub(crate) mod sac;
pub(crate) mod sac_classic;
pub(crate) mod state_space;
