//! The range checks of the configuration's sections: the first failed one becomes the
//! [`crate::error::Error::Config`] that names its field.

use super::{pilots, population};
use std::fmt;

/// Collects the first failed range check.
#[derive(Default)]
pub(crate) struct Checker {
    first: Option<String>,
}

impl Checker {
    pub(crate) fn check(&mut self, field: &str, ok: bool, rule: &str, got: impl fmt::Debug) {
        if !ok && self.first.is_none() {
            self.first = Some(format!("field `{field}` {rule} (got {got:?})"));
        }
    }
    pub(crate) fn positive(&mut self, field: &str, v: f64) {
        self.check(
            field,
            v.is_finite() && v > 0.0,
            "must be a finite number > 0",
            v,
        );
    }
    pub(crate) fn non_negative(&mut self, field: &str, v: f64) {
        self.check(
            field,
            v.is_finite() && v >= 0.0,
            "must be a finite number >= 0",
            v,
        );
    }
    /// State weights: finite and >= 0 each.
    pub(crate) fn state_weights(&mut self, field: &str, w: &[f64]) {
        let ok = w.iter().all(|v| v.is_finite() && *v >= 0.0);
        self.check(field, ok, "must be finite weights >= 0", w);
    }
    /// Input weights: finite and > 0 each.
    pub(crate) fn input_weights(&mut self, field: &str, w: &[f64]) {
        let ok = w.iter().all(|v| v.is_finite() && *v > 0.0);
        self.check(field, ok, "must be finite weights > 0", w);
    }
    /// A failed check whose message is already whole (it names its field).
    pub(crate) fn fail(&mut self, message: String) {
        if self.first.is_none() {
            self.first = Some(message);
        }
    }
    /// `v` in `[lo, hi]` (so finite).
    pub(crate) fn within(&mut self, field: &str, v: f64, lo: f64, hi: f64) {
        self.check(
            field,
            (lo..=hi).contains(&v),
            &format!("must be in [{lo}, {hi}]"),
            v,
        );
    }
    pub(crate) fn fraction(&mut self, field: &str, v: f64) {
        self.check(field, (0.0..=1.0).contains(&v), "must be in [0, 1]", v);
    }
    pub(crate) fn human(&mut self, field: &str, h: &pilots::HumanParams) {
        self.check(
            &format!("{field}.delay_ticks"),
            h.delay_ticks <= 600,
            "must be at most 600",
            h.delay_ticks,
        );
        self.positive(&format!("{field}.gain"), h.gain);
        self.fraction(&format!("{field}.motor_noise"), h.motor_noise);
        self.fraction(&format!("{field}.lapse"), h.lapse);
        self.fraction(&format!("{field}.learning_rate"), h.learning_rate);
    }
    pub(crate) fn operator(&mut self, field: &str, o: &population::OperatorParams) {
        self.check(
            &format!("{field}.delay_ticks"),
            o.delay_ticks <= 60,
            "must be at most 60",
            o.delay_ticks,
        );
        self.check(
            &format!("{field}.refractory_ticks"),
            (1..=60).contains(&o.refractory_ticks),
            "must be in [1, 60]",
            o.refractory_ticks,
        );
        self.within(&format!("{field}.press"), o.press, 0.5, 1.0);
        self.within(&format!("{field}.lead"), o.lead, 0.01, 5.0);
        self.fraction(&format!("{field}.learning_rate"), o.learning_rate);
        self.fraction(&format!("{field}.lapse_rate"), o.lapse_rate);
        self.check(
            &format!("{field}.lapse_ticks"),
            o.lapse_ticks <= 600,
            "must be at most 600",
            o.lapse_ticks,
        );
        self.within(&format!("{field}.remnant"), o.remnant, 0.0, 1.0);
        self.within(&format!("{field}.rest_tremor"), o.rest_tremor, 0.0, 0.4);
        self.within(
            &format!("{field}.descent_speed"),
            o.descent_speed,
            0.1,
            10.0,
        );
    }
    pub(crate) fn finish(self) -> crate::error::Result<()> {
        match self.first {
            None => Ok(()),
            Some(m) => Err(crate::error::Error::Config(m)),
        }
    }
}
