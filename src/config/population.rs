//! The simulated participants of `mbsc study`, `mbsc power` and `mbsc calibrate` (beyond the
//! SPEC): which model of a person, its centre, and how people spread around it.
//!
//! Two models:
//! - [`OperatorPopulation`] (the default): a manual-control operator built from human
//!   manual-control research, trait by trait (see [`OperatorParams`]), in the study's time base
//!   (one tick is 0.1 s of the participant's time, SPEC 2). Its centre and spreads are the ones
//!   `mbsc calibrate` fitted to three of the paper's numbers (see `docs/calibration/`).
//! - [`NoisyPopulation`] (`scenes/noisy-population.ron`): the scripted expert seen through a
//!   10-tick delay, with motor noise and random inputs; the model the first shipped results
//!   were made with, kept so that they can be made again.

use super::Checker;
use super::pilots::HumanParams;
use serde::{Deserialize, Serialize};

/// The scene's `population`: one of the two models of a person.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum PopulationConfig {
    /// Manual-control operators: intermittent, bang-bang, a novice's internal model that
    /// improves with practice, attention lapses.
    Operators(OperatorPopulation),
    /// The expert through a delay, noise and random inputs (the first shipped results).
    NoisyExperts(NoisyPopulation),
}

impl Default for PopulationConfig {
    fn default() -> Self {
        Self::Operators(OperatorPopulation::default())
    }
}

/// One simulated participant's parameters, of the population's model (drawn by the study,
/// recorded in its `participant.ron`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum ParticipantParams {
    Operator(OperatorParams),
    NoisyExpert(HumanParams),
}

/// One manual-control operator: how a participant sees, decides and moves the sticks.
///
/// Each trait names its source (see `shared/PEOPLE.md` for the numbers):
/// - `delay_ticks`: visual-motor reaction in tracking is about 0.2-0.3 s, so 2-3 ticks at the
///   study's 10 ticks per second.
/// - `refractory_ticks`: intermittent (act-and-wait) control, continuous observation with
///   action at most once per refractory period (Gawthrop, Loram, Lakie and Gollee 2011); van de
///   Kamp et al. 2013 measured 250, 350 and 550 ms for 0th-, 1st- and 2nd-order systems, and
///   the lander is 2nd order: about 5 ticks.
/// - `press`: bang-bang stick use with saturation (Young and Meiry 1965: operators of unstable
///   systems use a linear stick "in a bang-bang fashion", switching on lines in the phase
///   plane). The main stick is pushed up or down to `press`; the side stick to `press` either
///   way, or left at rest.
/// - `rest_tremor`: a thumb resting on the side stick is never quite at 0: the standard
///   deviation of its position, drawn at each decision, always inside the side engines'
///   threshold (motor remnant, Levison, Baron and Kleinman 1969).
/// - `lead`: the novice's internal model of the lander's momentum. The switching lines lead
///   each error by its rate times a lead time; a novice who underestimates the lander's linear
///   and rotational momentum brakes late, over-corrects, and oscillates (pilot-induced
///   oscillation), which grows into the wide excursions of the paper's User Only heatmaps.
///   1 is the expert's lead; below 1, momentum underestimated.
/// - `learning_rate`: practice: after each trial flown the lead moves this share of the way to
///   the lander's real one (1).
/// - `lapse_rate`, `lapse_ticks`: attention lapses as no input for a while (the sticks
///   released), not random input.
/// - `remnant`: observation noise proportional to each displayed quantity (Levison, Baron and
///   Kleinman 1969), as a share of it.
/// - `descent_speed`: the fastest descent toward the goal the participant aims for, m/s of
///   simulated time (a cautious pilot descends slowly).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OperatorParams {
    pub delay_ticks: usize,
    pub refractory_ticks: usize,
    pub press: f64,
    pub lead: f64,
    pub learning_rate: f64,
    pub lapse_rate: f64,
    pub lapse_ticks: usize,
    pub remnant: f64,
    pub rest_tremor: f64,
    pub descent_speed: f64,
}

impl Default for OperatorParams {
    fn default() -> Self {
        OPERATOR
    }
}

/// The population's centre: `lead`, `lapse_rate` and `descent_speed` as `mbsc calibrate` fitted
/// them (`docs/calibration/`), the other traits at their sources' values.
pub const OPERATOR: OperatorParams = OperatorParams {
    delay_ticks: 3,
    refractory_ticks: 5,
    press: 1.0,
    lead: 0.33041296623489097,
    learning_rate: 0.01,
    lapse_rate: 0.04118465503078993,
    lapse_ticks: 8,
    remnant: 0.05,
    rest_tremor: 0.1,
    descent_speed: 0.15448035465384202,
};

/// How operators spread around the centre.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OperatorPopulation {
    pub centre: OperatorParams,
    /// Standard deviation of the reaction delay, ticks (rounded, at least 1).
    pub delay_sd: f64,
    /// Standard deviation of the refractory period, ticks (rounded, at least 1).
    pub refractory_sd: f64,
    /// The lead varies log-normally by this (sd of its log): the people's spread of skill
    /// (fitted by `mbsc calibrate`).
    pub lead_log_sd: f64,
    /// Lapse rates vary log-normally by this.
    pub lapse_log_sd: f64,
    /// Learning rates are drawn from U[0, 2 x centre].
    pub learning_spread: bool,
    /// The spreads of the traits the paper's fit holds at its centre (0 by default: every
    /// participant has the centre's), which a population fitted to a lab's pilots
    /// (`mbsc calibrate --pilots`) or a recovery's known population may give: the descent speed
    /// and the resting tremor log-normally (sd of the log), the press and the lapse length
    /// normally (the lapse rounded to ticks). Drawn after the traits above, and written to a
    /// scene only when not 0, so that a scene without them keeps its bytes and its draws.
    #[serde(skip_serializing_if = "is_zero")]
    pub descent_log_sd: f64,
    #[serde(skip_serializing_if = "is_zero")]
    pub press_sd: f64,
    #[serde(skip_serializing_if = "is_zero")]
    pub lapse_ticks_sd: f64,
    #[serde(skip_serializing_if = "is_zero")]
    pub rest_tremor_log_sd: f64,
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

impl Default for OperatorPopulation {
    fn default() -> Self {
        Self {
            centre: OPERATOR,
            delay_sd: 0.5,
            refractory_sd: 1.0,
            lead_log_sd: 0.20040213650136096,
            lapse_log_sd: 0.5,
            learning_spread: true,
            descent_log_sd: 0.0,
            press_sd: 0.0,
            lapse_ticks_sd: 0.0,
            rest_tremor_log_sd: 0.0,
        }
    }
}

/// The first shipped population's centre: a novice who lands alone about 1 trial in 10.
/// Measured with `mbsc study --participants 8 --variant nonlinear --seed 2`: User Only blocks
/// 1.4 of 10 on average, 2% of the training and data-collection trials; with a 11-tick delay it
/// was 0.25 of 10, with lapses of 0.35 and noise 0.15 it was 2.1.
pub const NOVICE: HumanParams = HumanParams {
    delay_ticks: 10,
    gain: 1.0,
    motor_noise: 0.2,
    lapse: 0.4,
    learning_rate: 0.005,
};

/// Spread of the noisy-expert population around [`NOVICE`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NoisyPopulation {
    pub centre: HumanParams,
    /// Standard deviation of the delay, ticks.
    pub delay_sd: f64,
    /// Standard deviation of the gain scale.
    pub gain_sd: f64,
    /// Motor noise and lapse vary by this factor (log-normal, sd of the log).
    pub log_sd: f64,
    /// Learning rates are drawn from U[0, 2 x centre].
    pub learning_spread: bool,
}

impl Default for NoisyPopulation {
    fn default() -> Self {
        Self {
            centre: NOVICE,
            delay_sd: 1.0,
            gain_sd: 0.1,
            log_sd: 0.2,
            learning_spread: true,
        }
    }
}

impl PopulationConfig {
    /// Range checks of the `population` section.
    pub(super) fn validate(&self, c: &mut Checker) {
        match self {
            Self::Operators(p) => p.validate_as("population.Operators", c),
            Self::NoisyExperts(p) => {
                let f = "population.NoisyExperts";
                c.human(&format!("{f}.centre"), &p.centre);
                c.non_negative(&format!("{f}.delay_sd"), p.delay_sd);
                c.non_negative(&format!("{f}.gain_sd"), p.gain_sd);
                c.non_negative(&format!("{f}.log_sd"), p.log_sd);
            }
        }
    }
}

impl OperatorPopulation {
    /// Range checks of an operator population outside a scene (a population file's), the
    /// error naming the field under `field`.
    pub fn check(&self, field: &str) -> crate::error::Result<()> {
        let mut c = Checker::default();
        self.validate_as(field, &mut c);
        c.finish()
    }

    fn validate_as(&self, f: &str, c: &mut Checker) {
        let p = self;
        c.operator(&format!("{f}.centre"), &p.centre);
        c.within(&format!("{f}.delay_sd"), p.delay_sd, 0.0, 20.0);
        c.within(&format!("{f}.refractory_sd"), p.refractory_sd, 0.0, 20.0);
        c.within(&format!("{f}.lead_log_sd"), p.lead_log_sd, 0.0, 3.0);
        c.within(&format!("{f}.lapse_log_sd"), p.lapse_log_sd, 0.0, 3.0);
        c.within(&format!("{f}.descent_log_sd"), p.descent_log_sd, 0.0, 3.0);
        c.within(&format!("{f}.press_sd"), p.press_sd, 0.0, 1.0);
        c.within(&format!("{f}.lapse_ticks_sd"), p.lapse_ticks_sd, 0.0, 100.0);
        c.within(
            &format!("{f}.rest_tremor_log_sd"),
            p.rest_tremor_log_sd,
            0.0,
            3.0,
        );
    }
}
