//! SPEC 3: when a trial ends.

use super::Checker;
use serde::{Deserialize, Serialize};

/// SPEC 3: when a trial is a success.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SuccessConfig {
    /// Distance of the hull's centre to the goal (< 0.9 m).
    pub max_distance: f64,
    /// |vx| bound (paper 1.0 m/s; the code used 1.5).
    pub max_vx: f64,
    /// |vy| bound (1.0 m/s).
    pub max_vy: f64,
    /// |angular velocity| bound (0.3 rad/s).
    pub max_angular_velocity: f64,
    /// "Upright": |angle| below this (the paper gives no number; we use 0.2 rad, about 11.5 deg).
    pub max_tilt: f64,
}

impl Default for SuccessConfig {
    fn default() -> Self {
        Self {
            max_distance: 0.9,
            max_vx: 1.0,
            max_vy: 1.0,
            max_angular_velocity: 0.3,
            max_tilt: 0.2,
        }
    }
}

/// SPEC 3: the failure rules that are options.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrialConfig {
    /// The code ends a trial as a failure on any leg contact (true).
    pub leg_contact_ends_trial: bool,
    /// Not in the study: end a trial after this many recorded ticks (outcome `timeout`).
    pub timeout_ticks: Option<u32>,
}

impl Default for TrialConfig {
    fn default() -> Self {
        Self {
            leg_contact_ends_trial: true,
            timeout_ticks: None,
        }
    }
}

impl SuccessConfig {
    /// Range checks of the `success` section.
    pub(super) fn validate(&self, c: &mut Checker) {
        let su = self;
        c.positive("success.max_distance", su.max_distance);
        c.positive("success.max_vx", su.max_vx);
        c.positive("success.max_vy", su.max_vy);
        c.positive("success.max_angular_velocity", su.max_angular_velocity);
        c.positive("success.max_tilt", su.max_tilt);
    }
}

impl TrialConfig {
    /// Range checks of the `trial` section.
    pub(super) fn validate(&self, c: &mut Checker) {
        if let Some(t) = self.timeout_ticks {
            c.check(
                "trial.timeout_ticks",
                t >= 1,
                "must be at least 1 when given",
                t,
            );
        }
    }
}
