//! Physics: the Rapier world of SPEC section 1 and the engines that push the lander.

pub mod engines;
pub mod lander_body;
pub(crate) mod observe;
pub(crate) mod rapier;
pub(crate) mod step;
pub mod world;
