//! Autonomy: what the planner (SAC or LQR on the learned Koopman model) would do.
//!
//! Plain Rust: [`state_space`] (the model as `z' = A z + B(x) u`), [`cost`] (SPEC 6's
//! settings), [`sac`], [`sac_classic`], [`lqr`], [`planner`] (model + planner + hand-over),
//! [`alone`] (the planner as a pilot: the autonomy flying by itself, a baseline).
//! The Bevy side, [`plugin`], runs the active planner in the tick's `Autonomy` set; under User
//! Only nothing runs and [`AutonomyCommand`] stays `None`.

pub mod alone;
pub mod cost;
pub mod horizon;
pub mod lqr;
pub mod planner;
pub mod planning;
pub mod sac;
pub mod sac_classic;
pub mod state_space;
