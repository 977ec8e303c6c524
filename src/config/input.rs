//! SPEC 4: human input.

use super::Checker;
use serde::{Deserialize, Serialize};

/// Which hand holds the main-thruster stick.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum Hand {
    Left,
    #[default]
    Right,
}

/// SPEC 4: the gamepad mapping.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct InputConfig {
    /// The dominant hand's stick (vertical axis) drives the main engine (right).
    pub dominant_hand: Hand,
    /// The study's side-axis inversion (true). The study read the pad through ROS `joy`, whose
    /// horizontal axes are positive to the left, and inverted them: pushing the stick left fired
    /// the left engine (u2 < 0). `true` reproduces that; `false` flips the side axis.
    pub invert_side_axis: bool,
    /// Stick values with |v| below this are read as 0; above it the range is rescaled to [0, 1].
    pub dead_zone: f64,
}

impl Default for InputConfig {
    fn default() -> Self {
        Self {
            dominant_hand: Hand::Right,
            invert_side_axis: true,
            dead_zone: 0.05,
        }
    }
}

impl InputConfig {
    /// Range checks of the `input` section.
    pub(super) fn validate(&self, c: &mut Checker) {
        c.check(
            "input.dead_zone",
            (0.0..0.95).contains(&self.dead_zone),
            "must be in [0, 0.95)",
            self.dead_zone,
        );
    }
}
