//! The population from the pilots' own fits ([`super::traits`]), and its uncertainty.
//!
//! Each trait's centre and spread across people are estimated from the pilots' fitted values
//! and their standard errors by the method of moments of a random-effects model (DerSimonian
//! and Laird 1986): the centre is the pilots' mean, and the people's variance is the pilots'
//! variance less the mean of their fits' own sampling variances (at least 0), so that a trait
//! the fits measure loosely is not taken for a trait people differ in. Traits drawn
//! log-normally by the population ([`OperatorPopulation`]) are estimated on the log scale (the
//! standard error by the delta method, se / value).
//!
//! The population's uncertainty is the bootstrap's over the pilots (Efron and Tibshirani
//! 1993): each draw is the population of a resample of the pilots drawn with replacement. Those
//! draws are the populations `mbsc power --population` flies.
//!
//! `population.ron` ([`PopulationFile`]) is the one definition that `mbsc calibrate` writes and
//! `mbsc power --population` reads.

use super::traits::{PilotFit, get, is_fitted, set};
use crate::analysis::stats::{mean, sample_sd};
use crate::config::population::OperatorPopulation;
use crate::error::{Error, Result};
use crate::seed;
use rand::RngExt;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The name of the population file in a calibration's folder.
pub(crate) const POPULATION_FILE: &str = "population.ron";

/// Populations drawn by the bootstrap over the pilots, by default.
pub(crate) const DEFAULT_DRAWS: usize = 20;

/// The smallest value a log-scaled trait is taken at (a lapse rate of 0 has no log).
const LOG_FLOOR: f64 = 1e-4;

/// How the population spreads a trait.
#[derive(Clone, Copy)]
enum Spread {
    /// Normally, by the field this sets.
    Normal(fn(&mut OperatorPopulation, f64)),
    /// Log-normally, by the field this sets.
    LogNormal(fn(&mut OperatorPopulation, f64)),
    /// Not at all (the centre only: the learning rate's spread is `learning_spread`'s).
    CentreOnly,
}

/// Each fitted trait's spread in the population model.
fn spread(name: &str) -> Spread {
    match name {
        "delay_ticks" => Spread::Normal(|p, v| p.delay_sd = v),
        "refractory_ticks" => Spread::Normal(|p, v| p.refractory_sd = v),
        "press" => Spread::Normal(|p, v| p.press_sd = v),
        "lapse_ticks" => Spread::Normal(|p, v| p.lapse_ticks_sd = v),
        "lead" => Spread::LogNormal(|p, v| p.lead_log_sd = v),
        "lapse_rate" => Spread::LogNormal(|p, v| p.lapse_log_sd = v),
        "descent_speed" => Spread::LogNormal(|p, v| p.descent_log_sd = v),
        "rest_tremor" => Spread::LogNormal(|p, v| p.rest_tremor_log_sd = v),
        _ => Spread::CentreOnly,
    }
}

/// The population's spread of trait `name` (`None`: the model spreads it otherwise, or not),
/// on the scale [`population_of`] estimates it on.
pub(crate) fn spread_of(p: &OperatorPopulation, name: &str) -> Option<f64> {
    Some(match name {
        "delay_ticks" => p.delay_sd,
        "refractory_ticks" => p.refractory_sd,
        "press" => p.press_sd,
        "lapse_ticks" => p.lapse_ticks_sd,
        "lead" => p.lead_log_sd,
        "lapse_rate" => p.lapse_log_sd,
        "descent_speed" => p.descent_log_sd,
        "rest_tremor" => p.rest_tremor_log_sd,
        _ => return None,
    })
}

/// `population.ron`: a population fitted to pilots, the draws of its uncertainty, and the
/// pilots' own fits.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub(crate) struct PopulationFile {
    /// Where it came from (the pilots, or the calibration it stands for).
    pub(crate) source: String,
    /// How it was fitted.
    pub(crate) method: String,
    /// The population's point estimate.
    pub(crate) population: OperatorPopulation,
    /// Populations drawn from its uncertainty (none: the point estimate is taken as known).
    #[serde(default)]
    pub(crate) draws: Vec<OperatorPopulation>,
    /// Traits held at the starting population's values rather than fitted.
    #[serde(default)]
    pub(crate) held: Vec<String>,
    /// Each pilot's own fit.
    #[serde(default)]
    pub(crate) pilots: Vec<PilotFit>,
}

impl PopulationFile {
    /// Reads and checks `path`.
    pub(crate) fn read(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(Error::io("read", path))?;
        let file: Self = ron::from_str(&text).map_err(Error::in_file(path))?;
        let fields = std::iter::once("population".to_string())
            .chain((0..file.draws.len()).map(|i| format!("draws[{i}]")));
        for (p, field) in std::iter::once(&file.population)
            .chain(&file.draws)
            .zip(fields)
        {
            p.check(&field)
                .map_err(|e| Error::config(format!("{}: {e}", path.display())))?;
        }
        Ok(file)
    }

    /// The file's text.
    pub(crate) fn to_ron(&self) -> Result<String> {
        ron::ser::to_string_pretty(self, ron::ser::PrettyConfig::default()).map_err(Error::stopped)
    }

    /// The population replicate `r` of a power run flies: draw `r` mod the draws, or the point
    /// estimate when there are none.
    pub(crate) fn for_replicate(&self, r: u32) -> OperatorPopulation {
        if self.draws.is_empty() {
            self.population
        } else {
            self.draws[r as usize % self.draws.len()]
        }
    }
}

/// The population of `fits`, each trait not `held` estimated from them, the rest `base`'s.
pub(crate) fn population_of(
    fits: &[&PilotFit],
    base: &OperatorPopulation,
    held: &[String],
) -> OperatorPopulation {
    let mut pop = *base;
    if fits.is_empty() {
        return pop;
    }
    for &name in &super::traits::TRAITS {
        if !is_fitted(name, held) {
            continue;
        }
        let values: Vec<f64> = fits.iter().map(|f| get(&f.operator, name)).collect();
        let errors: Vec<f64> = fits
            .iter()
            .map(|f| f.of(name).map_or(0.0, |t| t.standard_error))
            .collect();
        let s = spread(name);
        let log = matches!(s, Spread::LogNormal(_));
        let (centre, people_sd) = if log {
            let logs: Vec<f64> = values.iter().map(|v| v.max(LOG_FLOOR).ln()).collect();
            let within: Vec<f64> = values
                .iter()
                .zip(&errors)
                .map(|(v, e)| (e / v.max(LOG_FLOOR)).powi(2))
                .collect();
            let (m, sd) = random_effects(&logs, &within);
            (m.exp(), sd)
        } else {
            let within: Vec<f64> = errors.iter().map(|e| e * e).collect();
            random_effects(&values, &within)
        };
        set(&mut pop.centre, name, centre);
        match s {
            Spread::Normal(f) | Spread::LogNormal(f) => f(&mut pop, people_sd),
            Spread::CentreOnly => {}
        }
    }
    clamp_to_model(&mut pop);
    pop
}

/// The mean, and the people's standard deviation by the method of moments: the values'
/// variance less their mean sampling variance `within` (DerSimonian and Laird 1986).
fn random_effects(values: &[f64], within: &[f64]) -> (f64, f64) {
    let between = sample_sd(values).map_or(0.0, |sd| sd * sd);
    (mean(values), (between - mean(within)).max(0.0).sqrt())
}

/// Keeps a fitted population inside the ranges a scene accepts.
fn clamp_to_model(p: &mut OperatorPopulation) {
    let c = &mut p.centre;
    c.press = c.press.clamp(0.5, 1.0);
    c.lead = c.lead.clamp(0.01, 5.0);
    c.learning_rate = c.learning_rate.clamp(0.0, 1.0);
    c.lapse_rate = c.lapse_rate.clamp(0.0, 1.0);
    c.rest_tremor = c.rest_tremor.clamp(0.0, 0.4);
    c.descent_speed = c.descent_speed.clamp(0.01, 5.0);
    c.refractory_ticks = c.refractory_ticks.clamp(1, 60);
    c.delay_ticks = c.delay_ticks.min(60);
    p.delay_sd = p.delay_sd.min(20.0);
    p.refractory_sd = p.refractory_sd.min(20.0);
    p.lead_log_sd = p.lead_log_sd.min(3.0);
    p.lapse_log_sd = p.lapse_log_sd.min(3.0);
    p.descent_log_sd = p.descent_log_sd.min(3.0);
    p.rest_tremor_log_sd = p.rest_tremor_log_sd.min(3.0);
    p.press_sd = p.press_sd.min(1.0);
    p.lapse_ticks_sd = p.lapse_ticks_sd.min(100.0);
}

/// `draws` populations, each of a resample of the pilots with replacement (from `seed`).
pub(crate) fn population_draws(
    fits: &[PilotFit],
    base: &OperatorPopulation,
    held: &[String],
    draws: usize,
    seed: u64,
) -> Vec<OperatorPopulation> {
    let mut rng = seed::stream(seed, seed::POPULATION_DRAW_STREAM);
    (0..draws)
        .map(|_| {
            let pick: Vec<&PilotFit> = (0..fits.len())
                .map(|_| &fits[rng.random_range(0..fits.len())])
                .collect();
            population_of(&pick, base, held)
        })
        .collect()
}

/// How the pilots are fitted: each one's bootstrap, the population's draws, their seed and the
/// traits held at the starting population's values.
#[derive(Debug, Clone, Serialize)]
pub(crate) struct PilotFitting {
    pub(crate) resamples: usize,
    pub(crate) draws: usize,
    pub(crate) seed: u64,
    pub(crate) held: Vec<String>,
}

/// Fits each of `people` (named by `names`) from their User Only trials, on `threads`
/// threads, and the population from those fits, `base`'s where held; `source` says whose.
pub(crate) fn fit_population(
    people: &[crate::analysis::report::Participant],
    base: &OperatorPopulation,
    how: &PilotFitting,
    threads: usize,
    source: String,
) -> Result<PopulationFile> {
    let slots: Vec<std::sync::Mutex<Option<PilotFit>>> =
        people.iter().map(|_| Default::default()).collect();
    crate::experiment::parallel((0..people.len()).collect(), threads, |i| {
        let p = &people[i];
        let flights = super::traits::user_only_flights(p);
        let boot = super::traits::Bootstrap {
            resamples: how.resamples,
            seed: seed::trial_seed(how.seed, i as u32),
        };
        let fit = super::traits::fit_pilot(&p.name, &flights, &base.centre, &how.held, boot)
            .ok_or_else(|| {
                Error::refused(format!(
                    "{} flew no User Only trial with recorded ticks: their traits cannot be fitted",
                    p.name
                ))
            })?;
        *slots[i].lock().expect("slot") = Some(fit);
        Ok(())
    })?;
    let pilots: Vec<PilotFit> = slots
        .into_iter()
        .map(|s| s.into_inner().expect("slot").expect("every pilot fitted"))
        .collect();
    let refs: Vec<&PilotFit> = pilots.iter().collect();
    Ok(PopulationFile {
        source,
        method: method_text(pilots.len(), how.draws),
        population: population_of(&refs, base, &how.held),
        draws: population_draws(&pilots, base, &how.held, how.draws, how.seed),
        held: how.held.clone(),
        pilots,
    })
}

/// The method, as the file and the report name it.
pub(crate) fn method_text(pilots: usize, draws: usize) -> String {
    format!(
        "each of {pilots} pilots' traits fitted to their User Only sticks (bootstrap over their trials); the population's centre and spread by the random-effects method of moments (DerSimonian and Laird 1986); {draws} draws of it by the bootstrap over the pilots"
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::calibrate::traits::TraitFit;
    use crate::config::population::OperatorParams;

    fn pilot(lead: f64, se: f64) -> PilotFit {
        let operator = OperatorParams {
            lead,
            ..OperatorParams::default()
        };
        PilotFit {
            pilot: "p".into(),
            trials: 1,
            ticks: 1,
            agreement: 1.0,
            operator,
            traits: vec![TraitFit {
                name: "lead".into(),
                value: lead,
                standard_error: se,
                ci90: (lead, lead),
                fitted: true,
            }],
        }
    }

    #[test]
    fn the_spread_is_the_pilots_less_their_fits_own() {
        let fits = [pilot(0.2, 0.0), pilot(0.8, 0.0)];
        let refs: Vec<&PilotFit> = fits.iter().collect();
        let base = OperatorPopulation::default();
        let p = population_of(&refs, &base, &[]);
        assert!((p.centre.lead - 0.4).abs() < 1e-12, "geometric mean");
        let sd = (2f64 * ((4f64).ln() / 2.0).powi(2)).sqrt();
        assert!((p.lead_log_sd - sd).abs() < 1e-12);
        // Fits as loose as the pilots are apart: no spread left for the people.
        let loose = [pilot(0.2, 1.0), pilot(0.8, 4.0)];
        let refs: Vec<&PilotFit> = loose.iter().collect();
        assert_eq!(population_of(&refs, &base, &[]).lead_log_sd, 0.0);
        // A held trait keeps the base's centre and spread.
        let p = population_of(&refs, &base, &["lead".to_string()]);
        assert_eq!(p.centre.lead, base.centre.lead);
        assert_eq!(p.lead_log_sd, base.lead_log_sd);
    }

    #[test]
    fn a_file_without_draws_flies_its_point_estimate_and_one_with_draws_each_in_turn() {
        let base = OperatorPopulation::default();
        let mut f = PopulationFile {
            source: "s".into(),
            method: "m".into(),
            population: base,
            draws: Vec::new(),
            held: Vec::new(),
            pilots: Vec::new(),
        };
        assert_eq!(f.for_replicate(7), base);
        let other = OperatorPopulation {
            lead_log_sd: 0.5,
            ..base
        };
        f.draws = vec![base, other];
        assert_eq!(f.for_replicate(3), other);
        let back: PopulationFile = ron::from_str(&f.to_ron().unwrap()).unwrap();
        assert_eq!(back, f);
    }
}
