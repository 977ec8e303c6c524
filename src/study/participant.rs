//! Simulated participants: a pilot whose parameters a researcher can read, and a seeded
//! population of them.
//!
//! The scene's `population` chooses the model: [`Operator`], the manual-control operator of
//! the default population, or [`Human`], the noisy expert of `scenes/noisy-population.ron`
//! (the expert through a delay, gain errors, motor noise and random inputs).
use crate::error::{Error, Result};

use crate::config::SceneConfig;
use crate::config::pilots::HumanParams;
use crate::config::population::{
    NoisyPopulation, OperatorParams, OperatorPopulation, ParticipantParams, PopulationConfig,
};
use crate::input::impaired::Human;
use crate::input::operator::Operator;
use crate::input::pilot::Pilot;
use crate::input::roster::{PilotChoice, scripted_pilot};
use crate::seed;
use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

/// The simulated participant as a pilot.
#[derive(Clone)]
pub enum Participant {
    Operator(Operator),
    NoisyExpert(Human),
}

impl Participant {
    fn pilot(&self) -> &dyn Pilot {
        match self {
            Self::Operator(o) => o,
            Self::NoisyExpert(h) => h,
        }
    }
    fn pilot_mut(&mut self) -> &mut dyn Pilot {
        match self {
            Self::Operator(o) => o,
            Self::NoisyExpert(h) => h,
        }
    }
    /// Its parameters.
    pub fn params(&self) -> ParticipantParams {
        match self {
            Self::Operator(o) => ParticipantParams::Operator(o.params),
            Self::NoisyExpert(h) => ParticipantParams::NoisyExpert(h.params),
        }
    }
}

impl Pilot for Participant {
    fn name(&self) -> &str {
        self.pilot().name()
    }
    fn reset(&mut self, trial_seed: u64) {
        self.pilot_mut().reset(trial_seed);
    }
    fn command(&mut self, x: &[f64; 6]) -> [f64; 2] {
        self.pilot_mut().command(x)
    }
}

/// Participant `index`'s pilot (its own random stream, named `participant-XX`).
pub fn participant_pilot(
    cfg: &SceneConfig,
    params: ParticipantParams,
    index: usize,
) -> Participant {
    let name = format!("participant-{index:02}");
    match params {
        ParticipantParams::Operator(p) => {
            Participant::Operator(Operator::named(p, &name, seed::PARTICIPANT_STREAM))
        }
        ParticipantParams::NoisyExpert(p) => {
            Participant::NoisyExpert(Human::named(cfg, p, &name, seed::PARTICIPANT_STREAM))
        }
    }
}

/// `participant-K`: the simulated participant `K` of the scene's population as drawn with `seed`
/// (the same person as participant `K` of `mbsc study --seed S`, starting unpractised).
pub fn population_pilot(index: usize, cfg: &SceneConfig, seed: u64) -> Participant {
    participant_pilot(cfg, cfg.population.participant(seed, index), index)
}

/// A normal draw of standard deviation `sd` (0 when `sd` is 0).
fn normal(sd: f64, rng: &mut ChaCha8Rng) -> f64 {
    Normal::new(0.0, sd.max(0.0))
        .expect("finite sd")
        .sample(rng)
}

impl PopulationConfig {
    /// Participant `index` of a population seeded with `seed`: always the same draw.
    pub fn participant(&self, seed: u64, index: usize) -> ParticipantParams {
        let mut rng = seed::stream(
            seed::trial_seed(seed, index as u32),
            seed::POPULATION_STREAM,
        );
        match self {
            Self::Operators(p) => ParticipantParams::Operator(p.draw(&mut rng)),
            Self::NoisyExperts(p) => ParticipantParams::NoisyExpert(p.draw(&mut rng)),
        }
    }
}

/// The rate `centre` drawn from U[0, 2 x centre] when `spread`, else `centre`.
fn learning_rate(centre: f64, spread: bool, rng: &mut ChaCha8Rng) -> f64 {
    if spread {
        rng.random_range(0.0..=2.0 * centre)
    } else {
        centre
    }
}

impl OperatorPopulation {
    fn draw(&self, rng: &mut ChaCha8Rng) -> OperatorParams {
        let c = self.centre;
        let ticks = |centre: usize, sd: f64, rng: &mut ChaCha8Rng| {
            (centre as f64 + normal(sd, rng)).round().clamp(1.0, 60.0) as usize
        };
        let mut p = OperatorParams {
            delay_ticks: ticks(c.delay_ticks, self.delay_sd, rng),
            refractory_ticks: ticks(c.refractory_ticks, self.refractory_sd, rng),
            lead: (c.lead * normal(self.lead_log_sd, rng).exp()).clamp(0.01, 5.0),
            lapse_rate: (c.lapse_rate * normal(self.lapse_log_sd, rng).exp()).clamp(0.0, 1.0),
            learning_rate: learning_rate(c.learning_rate, self.learning_spread, rng),
            ..c
        };
        // The spreads a scene may leave at 0 draw nothing then: the stream, and so every
        // participant drawn before they existed, stays as it was.
        if self.descent_log_sd > 0.0 {
            p.descent_speed =
                (c.descent_speed * normal(self.descent_log_sd, rng).exp()).clamp(0.01, 5.0);
        }
        if self.press_sd > 0.0 {
            p.press = (c.press + normal(self.press_sd, rng)).clamp(0.5, 1.0);
        }
        if self.lapse_ticks_sd > 0.0 {
            p.lapse_ticks = (c.lapse_ticks as f64 + normal(self.lapse_ticks_sd, rng))
                .round()
                .clamp(1.0, 600.0) as usize;
        }
        if self.rest_tremor_log_sd > 0.0 {
            p.rest_tremor =
                (c.rest_tremor * normal(self.rest_tremor_log_sd, rng).exp()).clamp(0.0, 0.4);
        }
        p
    }
}

impl NoisyPopulation {
    fn draw(&self, rng: &mut ChaCha8Rng) -> HumanParams {
        let c = self.centre;
        HumanParams {
            delay_ticks: (c.delay_ticks as f64 + normal(self.delay_sd, rng))
                .round()
                .clamp(0.0, 60.0) as usize,
            gain: (c.gain + normal(self.gain_sd, rng)).clamp(0.3, 2.0),
            motor_noise: (c.motor_noise * normal(self.log_sd, rng).exp()).clamp(0.0, 1.0),
            lapse: (c.lapse * normal(self.log_sd, rng).exp()).clamp(0.0, 1.0),
            learning_rate: learning_rate(c.learning_rate, self.learning_spread, rng),
        }
    }
}

/// A scripted pilot or `participant-K` (drawn with the run's `seed`); `autonomy` is refused
/// (only `mbsc simulate` flies a condition's planner by itself).
pub fn chosen_pilot(
    choice: PilotChoice,
    scene: &SceneConfig,
    seed: u64,
) -> Result<Box<dyn crate::input::pilot::Pilot>> {
    match choice {
        PilotChoice::Scripted(p) => Ok(scripted_pilot(p, scene)),
        PilotChoice::Participant(k) => Ok(Box::new(population_pilot(k, scene, seed))),
        PilotChoice::Autonomy => Err(Error::config(format!(
            "--pilot {} flies a condition's planner by itself in `mbsc simulate` only",
            PilotChoice::AUTONOMY
        ))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::population::{NOVICE, OPERATOR};

    #[test]
    fn participant_k_is_the_populations_draw() {
        let cfg = SceneConfig::default();
        let PilotChoice::Participant(k) = "participant-7".parse().unwrap() else {
            panic!("participant-7 is a participant");
        };
        let p = population_pilot(k, &cfg, 4);
        assert_eq!(p.params(), cfg.population.participant(4, 7));
        assert_eq!(p.name(), "participant-07");
        for bad in ["participant-", "participant-x", "participant-1.5"] {
            assert!(bad.parse::<PilotChoice>().is_err(), "{bad}");
        }
        assert!(matches!("expert".parse(), Ok(PilotChoice::Scripted(_))));
    }

    fn operators(pop: &PopulationConfig, n: usize) -> Vec<OperatorParams> {
        (0..n)
            .map(|i| match pop.participant(1, i) {
                ParticipantParams::Operator(o) => o,
                other => panic!("not an operator: {other:?}"),
            })
            .collect()
    }

    #[test]
    fn the_operator_population_is_seeded_and_centred() {
        let pop = PopulationConfig::default();
        assert_eq!(pop.participant(4, 2), pop.participant(4, 2));
        assert_ne!(pop.participant(4, 2), pop.participant(4, 3));
        let ps = operators(&pop, 400);
        let mean = |f: &dyn Fn(&OperatorParams) -> f64| ps.iter().map(f).sum::<f64>() / 400.0;
        let d = mean(&|p| p.delay_ticks as f64);
        assert!((d - OPERATOR.delay_ticks as f64).abs() < 0.2, "{d}");
        let r = mean(&|p| p.refractory_ticks as f64);
        assert!((r - OPERATOR.refractory_ticks as f64).abs() < 0.3, "{r}");
        let mut leads: Vec<f64> = ps.iter().map(|p| p.lead).collect();
        leads.sort_by(f64::total_cmp);
        assert!(
            (leads[200] / OPERATOR.lead - 1.0).abs() < 0.1,
            "median lead {}",
            leads[200]
        );
        // Log-normal: the 5th and 95th percentiles lie exp(-/+ 1.645 sd) from the median.
        let sd = OperatorPopulation::default().lead_log_sd;
        for (q, z) in [(20, -1.645), (380, 1.645)] {
            let want = (z * sd).exp();
            let got = leads[q] / leads[200];
            assert!(
                (got / want - 1.0).abs() < 0.06,
                "percentile {q}: {got} (want {want})"
            );
        }
        // No spread: everyone is the centre.
        let still = PopulationConfig::Operators(OperatorPopulation {
            delay_sd: 0.0,
            refractory_sd: 0.0,
            lead_log_sd: 0.0,
            lapse_log_sd: 0.0,
            learning_spread: false,
            ..OperatorPopulation::default()
        });
        assert!(operators(&still, 20).iter().all(|p| *p == OPERATOR));
    }

    #[test]
    fn the_noisy_population_is_the_first_shipped_one() {
        let pop = PopulationConfig::NoisyExperts(NoisyPopulation::default());
        let ps: Vec<HumanParams> = (0..400)
            .map(|i| match pop.participant(1, i) {
                ParticipantParams::NoisyExpert(h) => h,
                other => panic!("not a noisy expert: {other:?}"),
            })
            .collect();
        let mean_delay = ps.iter().map(|p| p.delay_ticks as f64).sum::<f64>() / 400.0;
        assert!((mean_delay - 10.0).abs() < 0.3, "{mean_delay}");
        let mut lapses: Vec<f64> = ps.iter().map(|p| p.lapse).collect();
        lapses.sort_by(f64::total_cmp);
        assert!(
            (lapses[200] - NOVICE.lapse).abs() < 0.03,
            "median lapse {}",
            lapses[200]
        );
        let mut h = participant_pilot(
            &SceneConfig::default(),
            ParticipantParams::NoisyExpert(HumanParams {
                learning_rate: 0.1,
                ..NOVICE
            }),
            0,
        );
        let Participant::NoisyExpert(ref mut h) = h else {
            unreachable!()
        };
        h.reset(1);
        let first = h.current();
        for s in 2..12 {
            h.reset(s);
        }
        let later = h.current();
        assert!(
            later.0 < first.0 && later.1 < first.1,
            "{first:?} -> {later:?}"
        );
    }
}
