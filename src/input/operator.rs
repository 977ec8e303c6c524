//! A manual-control operator: the simulated study participant of the default population.
//!
//! Each tick the operator sees the state `delay_ticks` old through proportional observation
//! noise (the remnant), and at most once per refractory period decides each thruster anew from
//! switching lines in the phase plane, then holds the sticks there (intermittent, bang-bang
//! control). The switching lines lead each error by its rate times a lead time; the novice's
//! lead is a share `lead` of the lander's real one and grows toward it with practice. Attention
//! lapses release both sticks for `lapse_ticks` (both at 0: no thrust). The traits and their sources are documented
//! on [`OperatorParams`].
//!
//! The switching lines are the expert's cascade ([`super::pilot::ExpertGains`]) with each lead
//! time scaled: horizontally a wanted tilt `a* = clip(g_x (e_x + lead tau_x v_x), tilt)`; the
//! attitude line `s_a = (a - a*) + lead tau_a w`, fired when `|s_a|` passes a dead band; the
//! vertical line `s_y = e_y + lead tau_y v_y`, with the descent limited to `descent_speed`,
//! fired below it.

use crate::config::population::OperatorParams;

use super::pilot::{Delayed, ExpertGains, Pilot};
use crate::seed;
use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

/// Half-width of the attitude line's dead band, rad: errors smaller than this are left alone
/// (the side engines need |u2| > 0.5, so there is no gentle correction to make).
pub const ATTITUDE_DEAD_BAND: f64 = 0.05;

/// Magnitude of gravity the operator's horizontal line assumes, m/s^2 (SPEC 1).
const GRAVITY: f64 = 10.0;

/// The operator as a pilot.
#[derive(Clone)]
pub struct Operator {
    pub params: OperatorParams,
    /// Trials flown so far (practice).
    pub trials_flown: u32,
    /// The lead in the trial being flown.
    lead_now: f64,
    seen: Delayed,
    held: [f64; 2],
    since_decision: usize,
    lapse_left: usize,
    rng: ChaCha8Rng,
    stream: u64,
    name: String,
}

impl Operator {
    /// Operator `name` drawing from its own random stream `stream`.
    pub fn named(params: OperatorParams, name: &str, stream: u64) -> Self {
        Self {
            params,
            trials_flown: 0,
            lead_now: params.lead,
            seen: Delayed::default(),
            held: [0.0; 2],
            since_decision: usize::MAX,
            lapse_left: 0,
            rng: seed::stream(0, stream),
            stream,
            name: name.to_string(),
        }
    }

    /// The lead after `trials` trials of practice.
    pub fn lead_after(params: &OperatorParams, trials: u32) -> f64 {
        let keep = (1.0 - params.learning_rate)
            .clamp(0.0, 1.0)
            .powi(trials as i32);
        1.0 - (1.0 - params.lead) * keep
    }

    /// The lead in the trial being flown.
    pub fn lead(&self) -> f64 {
        self.lead_now
    }

    /// The sticks the operator decides on for perceived state `x`, before the resting thumb's
    /// tremor ([`decide`] with the lead of the trial being flown).
    pub fn decide(&self, x: &[f64; 6]) -> [f64; 2] {
        decide(&self.params, self.lead_now, x)
    }

    fn perceive(&mut self, x: [f64; 6]) -> [f64; 6] {
        let r = self.params.remnant;
        if r == 0.0 {
            return x;
        }
        x.map(|v| {
            let n: f64 = StandardNormal.sample(&mut self.rng);
            v * (1.0 + r * n)
        })
    }
}

/// The sticks an operator of traits `params` decides on for perceived state `x` with lead
/// `lead`, before the resting thumb's tremor: the main stick pushed up or down to `press`
/// (bang-bang, saturated both ways), the side stick pushed to `press` either way or left at
/// rest (0). `mbsc calibrate` fits a pilot's traits by it from their recorded sticks.
pub fn decide(params: &OperatorParams, lead: f64, x: &[f64; 6]) -> [f64; 2] {
    let g = ExpertGains::default();
    let press = params.press;
    let (ex, ey, a, vx, vy, w) = (x[0], x[1], x[2], x[3], x[4], x[5]);
    // Horizontal: a positive tilt accelerates to the left (the expert's cascade, lead
    // 1 / kp_x, gain kv_x kp_x / g).
    let tilt =
        (g.kv_x * g.kp_x / GRAVITY * (ex + lead * vx / g.kp_x)).clamp(-g.tilt_max, g.tilt_max);
    // Attitude: u2 > 0 turns clockwise (lead 1 / kp_a).
    let s_a = (a - tilt) + lead * w / g.kp_a;
    let side = if s_a > ATTITUDE_DEAD_BAND {
        press
    } else if s_a < -ATTITUDE_DEAD_BAND {
        -press
    } else {
        0.0
    };
    // Vertical: fire below the line e_y + lead v_y / kp_y = 0, the descent limited; never
    // while upside down.
    let vy_floor = -params.descent_speed;
    let s_y = ey + lead * vy / g.kp_y;
    let too_fast = vy < vy_floor;
    let main = if a.cos() > 0.0 && (s_y < 0.0 || too_fast) {
        press
    } else {
        -press
    };
    [main, side]
}

impl Pilot for Operator {
    fn name(&self) -> &str {
        &self.name
    }

    fn reset(&mut self, trial_seed: u64) {
        self.lead_now = Self::lead_after(&self.params, self.trials_flown);
        self.trials_flown += 1;
        self.seen.clear();
        self.held = [0.0; 2];
        self.since_decision = usize::MAX;
        self.lapse_left = 0;
        self.rng = seed::stream(trial_seed, seed::PILOT_STREAM ^ self.stream);
    }

    fn command(&mut self, x: &[f64; 6]) -> [f64; 2] {
        let old = self.seen.see(x, self.params.delay_ticks);
        let seen = self.perceive(old);
        if self.lapse_left > 0 {
            self.lapse_left -= 1;
            return [0.0; 2];
        }
        if self.params.lapse_rate > 0.0 && self.rng.random_range(0.0..1.0) < self.params.lapse_rate
        {
            self.lapse_left = self.params.lapse_ticks.saturating_sub(1);
            self.since_decision = usize::MAX;
            return [0.0; 2];
        }
        if self.since_decision >= self.params.refractory_ticks {
            self.held = self.decide(&seen);
            // A thumb resting on the side stick is never quite at 0 (well inside the side
            // engines' threshold of 0.5).
            if self.held[1] == 0.0 && self.params.rest_tremor > 0.0 {
                let n: f64 = StandardNormal.sample(&mut self.rng);
                self.held[1] = (self.params.rest_tremor * n).clamp(-0.4, 0.4);
            }
            self.since_decision = 0;
        }
        self.since_decision = self.since_decision.saturating_add(1);
        self.held
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn calm() -> OperatorParams {
        OperatorParams {
            delay_ticks: 0,
            refractory_ticks: 1,
            lapse_rate: 0.0,
            remnant: 0.0,
            rest_tremor: 0.0,
            ..OperatorParams::default()
        }
    }

    #[test]
    fn the_sticks_are_bang_bang_and_point_the_right_way() {
        let o = Operator::named(calm(), "o", 1);
        // Far below the goal, at rest: the main engine pushed.
        assert_eq!(o.decide(&[0.0, -3.0, 0.0, 0.0, 0.0, 0.0])[0], 1.0);
        // Above the goal and rising: pulled down.
        assert_eq!(o.decide(&[0.0, 2.0, 0.0, 0.0, 1.0, 0.0])[0], -1.0);
        // Tilted right (clockwise, a < 0) at rest over the goal: turn back counter-clockwise.
        assert_eq!(o.decide(&[0.0, 0.0, -0.4, 0.0, 0.0, 0.0])[1], -1.0);
        // Upright, at the goal, still: nothing on the side.
        assert_eq!(o.decide(&[0.0, 0.0, 0.0, 0.0, 0.0, 0.0])[1], 0.0);
        // Upside down: never the main engine.
        assert_eq!(o.decide(&[0.0, -3.0, 3.1, 0.0, 0.0, 0.0])[0], -1.0);
    }

    #[test]
    fn decisions_are_held_for_the_refractory_period_and_lapses_release_the_sticks() {
        let mut o = Operator::named(
            OperatorParams {
                refractory_ticks: 4,
                ..calm()
            },
            "o",
            1,
        );
        o.reset(3);
        let below = [0.0, -3.0, 0.0, 0.0, 0.0, 0.0];
        let above = [0.0, 3.0, 0.0, 0.0, 2.0, 0.0];
        assert_eq!(o.command(&below)[0], 1.0);
        // Three more ticks of the held decision although the state now says release.
        for _ in 0..3 {
            assert_eq!(o.command(&above)[0], 1.0);
        }
        assert_eq!(o.command(&above)[0], -1.0);
        let mut lapsing = Operator::named(
            OperatorParams {
                lapse_rate: 1.0,
                lapse_ticks: 5,
                ..calm()
            },
            "o",
            1,
        );
        lapsing.reset(3);
        assert!((0..20).all(|_| lapsing.command(&below) == [0.0; 2]));
    }

    #[test]
    fn practice_brings_the_lead_toward_the_landers_real_one() {
        let p = OperatorParams {
            lead: 0.4,
            learning_rate: 0.1,
            ..calm()
        };
        assert_eq!(Operator::lead_after(&p, 0), 0.4);
        let l10 = Operator::lead_after(&p, 10);
        assert!((l10 - (1.0 - 0.6 * 0.9f64.powi(10))).abs() < 1e-12, "{l10}");
        let mut o = Operator::named(p, "o", 1);
        o.reset(1);
        assert_eq!(o.lead(), 0.4);
        o.reset(2);
        assert!((o.lead() - 0.46).abs() < 1e-12);
    }

    #[test]
    fn the_reaction_delay_acts_on_old_states() {
        let mut o = Operator::named(
            OperatorParams {
                delay_ticks: 2,
                ..calm()
            },
            "o",
            1,
        );
        o.reset(1);
        let below = [0.0, -3.0, 0.0, 0.0, 0.0, 0.0];
        let above = [0.0, 3.0, 0.0, 0.0, 2.0, 0.0];
        assert_eq!(o.command(&below)[0], 1.0);
        assert_eq!(o.command(&above)[0], 1.0);
        assert_eq!(o.command(&above)[0], 1.0);
        assert_eq!(o.command(&above)[0], -1.0);
        // The resting side stick trembles inside the engines' threshold.
        let mut t = Operator::named(
            OperatorParams {
                rest_tremor: 0.1,
                ..calm()
            },
            "o",
            1,
        );
        t.reset(1);
        let rest: Vec<f64> = (0..200).map(|_| t.command(&[0.0; 6])[1]).collect();
        assert!(rest.iter().all(|u| u.abs() <= 0.4) && rest.iter().any(|u| *u != 0.0));
    }
}
