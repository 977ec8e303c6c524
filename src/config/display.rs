//! What the participant's screen shows (the game's own choices; not in SPEC).

use serde::{Deserialize, Serialize};

/// The participant's HUD.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DisplayConfig {
    /// Name the condition (User Only, General Koopman, ...) on the participant's HUD during the
    /// protocol. Off by default: participants are blind to the condition, as in a study; the
    /// experimenter's panel (O / F1) always names it, and free play names the condition the
    /// player chose.
    pub show_condition: bool,
    /// After a trial ends, its outcome shows this long (s) before the next trial starts, the
    /// game held meanwhile (1.5; 0: the next trial starts at once).
    pub outcome_seconds: f64,
}

impl Default for DisplayConfig {
    fn default() -> Self {
        Self {
            show_condition: false,
            outcome_seconds: 1.5,
        }
    }
}

impl DisplayConfig {
    /// Whether it holds the defaults (a scene record leaves the section out then, so the
    /// records and hashes of scenes from before the section are unchanged).
    pub fn is_default(&self) -> bool {
        *self == Self::default()
    }

    /// Range checks of the `display` section.
    pub(super) fn validate(&self, c: &mut super::Checker) {
        c.check(
            "display.outcome_seconds",
            (0.0..=10.0).contains(&self.outcome_seconds),
            "must be in [0, 10]",
            self.outcome_seconds,
        );
    }
}
