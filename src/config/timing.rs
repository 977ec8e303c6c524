//! SPEC 2: timing (the state and control are fixed by the code: 6 states, 2 inputs).

use super::Checker;
use serde::{Deserialize, Serialize};

/// SPEC 2: wall-clock pacing of control ticks in the game (headless runs ignore it).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TimingConfig {
    /// Control ticks per second of wall-clock time: 10 in the study (simulated time runs at
    /// 0.2x), 50 in the real-time preset.
    pub ticks_per_second: f64,
}

impl Default for TimingConfig {
    fn default() -> Self {
        Self {
            ticks_per_second: 10.0,
        }
    }
}

impl TimingConfig {
    /// Range checks of the `timing` section.
    pub(super) fn validate(&self, c: &mut Checker) {
        let t = self;
        c.check(
            "timing.ticks_per_second",
            t.ticks_per_second >= 1.0 && t.ticks_per_second <= 1000.0,
            "must be in [1, 1000]",
            t.ticks_per_second,
        );
    }
}
