//! One pilot's operator traits, fitted from their User Only trials: the part of the protocol
//! where no autonomy acts, so the sticks are the person's alone.
//!
//! The fit reads the recorded sticks against the recorded states, as manual-control research
//! fits a pilot model to a pilot's control time histories (McRuer and Jex 1967; Zaal et al.
//! 2009, by maximum likelihood), here for the operator of [`crate::input::operator`]:
//!
//! - **Lapses** are the ticks with both sticks released (a deciding operator always pushes the
//!   main stick one way or the other): `lapse_rate` is the share of chances on which one began,
//!   `lapse_ticks` their mean length.
//! - **`press`** is the median main-stick deflection outside lapses.
//! - **`refractory_ticks`**: the sticks change only when the operator decides, every refractory
//!   period and on the tick a lapse ends; the longest period that explains (nearly) every
//!   change recorded.
//! - **`rest_tremor`**: the root mean square of the side stick when the operator left it at rest.
//! - **`delay_ticks`, `lead`, `learning_rate`, `descent_speed`**: the values whose decisions
//!   ([`decide`], on the state `delay_ticks` old, with the lead practice has given by each
//!   trial) agree with the most recorded decisions, both sticks, by a coordinate search over
//!   each trait's grid.
//! - **`remnant`**, the observation noise, is not fitted: agreement cannot tell it from a
//!   change of lead, so it stays at its source's value (and every trait the caller names).
//!
//! The uncertainty of each trait is the bootstrap's over the pilot's trials (Efron and
//! Tibshirani 1993): [`Bootstrap::resamples`] refits of trials drawn with replacement, their
//! standard deviation and 90% percentile interval.

use super::sticks::{
    Flight, awake_sticks, decision_ticks, lapse_length, lapse_runs, lapse_ticks, refractory,
};
use crate::analysis::report::Participant;
use crate::analysis::stats::{quantile, sample_sd};
use crate::config::population::OperatorParams;
use crate::config::{Condition, Variant};
use crate::input::operator::{Operator, decide};
use crate::seed;
use rand::RngExt;
use serde::{Deserialize, Serialize};

/// A side stick inside this is at rest (the side engines fire past 0.5).
const AT_REST: f64 = 0.45;
/// Rounds of the coordinate search.
const ROUNDS: usize = 4;
/// Points of the fine scan between a continuous trait's grid neighbours.
const FINE_STEPS: usize = 24;

/// The traits, by name, with how each is read from and written to an operator's parameters.
pub(crate) const TRAITS: [&str; 10] = [
    "delay_ticks",
    "refractory_ticks",
    "press",
    "lead",
    "learning_rate",
    "lapse_rate",
    "lapse_ticks",
    "remnant",
    "rest_tremor",
    "descent_speed",
];

/// Trait `name` of `p`.
pub(crate) fn get(p: &OperatorParams, name: &str) -> f64 {
    match name {
        "delay_ticks" => p.delay_ticks as f64,
        "refractory_ticks" => p.refractory_ticks as f64,
        "press" => p.press,
        "lead" => p.lead,
        "learning_rate" => p.learning_rate,
        "lapse_rate" => p.lapse_rate,
        "lapse_ticks" => p.lapse_ticks as f64,
        "remnant" => p.remnant,
        "rest_tremor" => p.rest_tremor,
        "descent_speed" => p.descent_speed,
        _ => f64::NAN,
    }
}

/// `p` with trait `name` set to `v` (ticks rounded).
pub(crate) fn set(p: &mut OperatorParams, name: &str, v: f64) {
    let ticks = |v: f64| v.round().max(0.0) as usize;
    match name {
        "delay_ticks" => p.delay_ticks = ticks(v),
        "refractory_ticks" => p.refractory_ticks = ticks(v).max(1),
        "press" => p.press = v,
        "lead" => p.lead = v,
        "learning_rate" => p.learning_rate = v,
        "lapse_rate" => p.lapse_rate = v,
        "lapse_ticks" => p.lapse_ticks = ticks(v).max(1),
        "remnant" => p.remnant = v,
        "rest_tremor" => p.rest_tremor = v,
        "descent_speed" => p.descent_speed = v,
        _ => {}
    }
}

/// The traits `mbsc calibrate --pilots` holds at the scene population's values unless told
/// otherwise (`--hold`): those a recovery (docs/participants.md, "Which traits a lab can fit")
/// did not find identifiable from 8 pilots.
pub(crate) const HELD_BY_DEFAULT: [&str; 0] = [];

/// A participant's User Only trials, in the order flown: the introduction (training and data
/// collection), then the nonlinear session's User Only block. A trial's practice counts every
/// trial before it, the introduction's first (the sessions follow it).
pub(crate) fn user_only_flights(p: &Participant) -> Vec<Flight> {
    let mut out = Vec::new();
    let mut intro: Vec<_> = p.intro.iter().collect();
    intro.sort_by_key(|t| t.index);
    let session: Vec<_> = p
        .sessions
        .get(&Variant::Nonlinear)
        .map(|s| {
            let mut s: Vec<_> = s.iter().collect();
            s.sort_by_key(|t| t.index);
            s
        })
        .unwrap_or_default();
    for (k, t) in intro.iter().chain(session.iter()).enumerate() {
        if t.condition == Condition::UserOnly && !t.x.is_empty() {
            out.push(Flight {
                practice: k as u32,
                x: t.x.clone(),
                u: t.u.clone(),
            });
        }
    }
    out
}

/// A fitted trait: the estimate, the bootstrap's standard deviation and 90% interval, and
/// whether it was fitted or held at the given value.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub(crate) struct TraitFit {
    #[serde(rename = "trait")]
    pub(crate) name: String,
    pub(crate) value: f64,
    pub(crate) standard_error: f64,
    pub(crate) ci90: (f64, f64),
    pub(crate) fitted: bool,
}

/// A pilot's fit: the operator it gives and each trait's.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub(crate) struct PilotFit {
    pub(crate) pilot: String,
    pub(crate) trials: usize,
    pub(crate) ticks: usize,
    /// The share of recorded decisions the fitted operator makes alike (both sticks).
    pub(crate) agreement: f64,
    pub(crate) operator: OperatorParams,
    pub(crate) traits: Vec<TraitFit>,
}

impl PilotFit {
    /// Trait `name`'s fit.
    pub(crate) fn of(&self, name: &str) -> Option<&TraitFit> {
        self.traits.iter().find(|t| t.name == name)
    }
}

/// The bootstrap of one pilot's fit.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Bootstrap {
    pub(crate) resamples: usize,
    pub(crate) seed: u64,
}

/// Fits `pilot`'s traits from their User Only `flights`; the traits in `held` (and the
/// remnant) keep `base`'s values. `None` when there is no tick to fit.
pub(crate) fn fit_pilot(
    pilot: &str,
    flights: &[Flight],
    base: &OperatorParams,
    held: &[String],
    boot: Bootstrap,
) -> Option<PilotFit> {
    let ticks: usize = flights.iter().map(|f| f.x.len()).sum();
    if ticks == 0 {
        return None;
    }
    let point = fit(flights, base, held);
    let mut rng = seed::stream(boot.seed, seed::PILOT_FIT_STREAM);
    let resampled: Vec<OperatorParams> = (0..boot.resamples)
        .map(|_| {
            let draw: Vec<Flight> = (0..flights.len())
                .map(|_| flights[rng.random_range(0..flights.len())].clone())
                .collect();
            fit(&draw, base, held)
        })
        .collect();
    let traits = TRAITS
        .iter()
        .map(|&name| {
            let mut values: Vec<f64> = resampled.iter().map(|p| get(p, name)).collect();
            values.sort_by(f64::total_cmp);
            let fitted = is_fitted(name, held);
            let sd = sample_sd(&values).unwrap_or(0.0);
            let v = get(&point, name);
            TraitFit {
                name: name.to_string(),
                value: v,
                standard_error: if fitted { sd } else { 0.0 },
                ci90: match (quantile(&values, 0.05), quantile(&values, 0.95)) {
                    (Some(lo), Some(hi)) if fitted => (lo, hi),
                    _ => (v, v),
                },
                fitted,
            }
        })
        .collect();
    Some(PilotFit {
        pilot: pilot.to_string(),
        trials: flights.len(),
        ticks,
        agreement: agreement(flights, &point),
        operator: point,
        traits,
    })
}

/// Whether trait `name` is fitted (not the remnant, not held).
pub(crate) fn is_fitted(name: &str, held: &[String]) -> bool {
    name != "remnant" && !held.iter().any(|h| h == name)
}

/// The point fit.
fn fit(flights: &[Flight], base: &OperatorParams, held: &[String]) -> OperatorParams {
    let mut p = *base;
    let free = |name: &str| is_fitted(name, held);
    let lapse: Vec<Vec<bool>> = flights.iter().map(lapse_ticks).collect();
    let runs = lapse_runs(&lapse);
    if free("lapse_ticks")
        && let Some(l) = lapse_length(&runs)
    {
        p.lapse_ticks = l;
    }
    if free("lapse_rate") {
        // A run may hold several lapses begun back to back: each whole length a lapse.
        let l = p.lapse_ticks.max(1) as f64;
        let lapses: f64 = runs
            .iter()
            .map(|r| (r.ticks as f64 / l).round().max(1.0))
            .sum();
        let awake = lapse.iter().flatten().filter(|on| !**on).count() as f64;
        p.lapse_rate = if awake + lapses > 0.0 {
            lapses / (awake + lapses)
        } else {
            base.lapse_rate
        };
    }
    if free("press") {
        let mut pushed: Vec<f64> = awake_sticks(flights, &lapse).map(|u| u[0].abs()).collect();
        pushed.sort_by(f64::total_cmp);
        if let Some(median) = quantile(&pushed, 0.5) {
            p.press = median.clamp(0.5, 1.0);
        }
    }
    if free("refractory_ticks") {
        p.refractory_ticks = refractory(flights, &lapse);
    }
    let decisions: Vec<Vec<usize>> = flights
        .iter()
        .zip(&lapse)
        .map(|(f, l)| decision_ticks(f.x.len(), l, p.refractory_ticks))
        .collect();
    if free("rest_tremor") {
        let rest: Vec<f64> = flights
            .iter()
            .zip(&decisions)
            .flat_map(|(f, d)| d.iter().map(|&t| f.u[t][1]))
            .filter(|s| s.abs() < AT_REST)
            .collect();
        if !rest.is_empty() {
            p.rest_tremor = (rest.iter().map(|s| s * s).sum::<f64>() / rest.len() as f64)
                .sqrt()
                .clamp(0.0, 0.4);
        }
    }
    search(flights, &decisions, &mut p, &free);
    p
}

/// The grids of the searched traits.
fn grid(name: &str) -> Vec<f64> {
    let log = |lo: f64, hi: f64, n: usize| -> Vec<f64> {
        (0..n)
            .map(|i| lo * (hi / lo).powf(i as f64 / (n - 1) as f64))
            .collect()
    };
    match name {
        "delay_ticks" => (0..=10).map(f64::from).collect(),
        "lead" => log(0.02, 3.0, 61),
        "descent_speed" => log(0.02, 1.5, 51),
        "learning_rate" => (0..=25).map(|i| i as f64 * 0.002).collect(),
        _ => Vec::new(),
    }
}

/// The coordinate search over delay, lead, descent speed and learning rate.
fn search(
    flights: &[Flight],
    decisions: &[Vec<usize>],
    p: &mut OperatorParams,
    free: &dyn Fn(&str) -> bool,
) {
    let names = ["delay_ticks", "lead", "descent_speed", "learning_rate"];
    let mut best = score(flights, decisions, p);
    for _ in 0..ROUNDS {
        let before = *p;
        for name in names.iter().filter(|n| free(n)) {
            for v in grid(name) {
                let mut q = *p;
                set(&mut q, name, v);
                let s = score(flights, decisions, &q);
                if s > best {
                    best = s;
                    *p = q;
                }
            }
        }
        if *p == before {
            break;
        }
    }
    // Then each continuous trait finely, within a step of its grid either side.
    for _ in 0..2 {
        for name in ["lead", "descent_speed", "learning_rate"]
            .iter()
            .filter(|n| free(n))
        {
            let g = grid(name);
            let v = get(p, name);
            let i = g.iter().position(|x| *x >= v).unwrap_or(g.len() - 1);
            let (lo, hi) = (g[i.saturating_sub(1)], g[(i + 1).min(g.len() - 1)]);
            for k in 0..=FINE_STEPS {
                let mut q = *p;
                set(&mut q, name, lo + (hi - lo) * k as f64 / FINE_STEPS as f64);
                let s = score(flights, decisions, &q);
                if s > best {
                    best = s;
                    *p = q;
                }
            }
        }
    }
}

/// Decisions made alike by `p` (each stick one point).
fn score(flights: &[Flight], decisions: &[Vec<usize>], p: &OperatorParams) -> u64 {
    let mut n = 0;
    for (f, d) in flights.iter().zip(decisions) {
        let lead = Operator::lead_after(p, f.practice);
        for &t in d {
            let seen = &f.x[t.saturating_sub(p.delay_ticks)];
            let [main, side] = decide(p, lead, seen);
            let u = f.u[t];
            n += u64::from((main > 0.0) == (u[0] > 0.0));
            n += u64::from(side_class(side) == side_class(u[1]));
        }
    }
    n
}

fn side_class(s: f64) -> i8 {
    if s > 0.5 {
        1
    } else if s < -0.5 {
        -1
    } else {
        0
    }
}

/// The share of recorded decisions (both sticks) `p` makes alike.
fn agreement(flights: &[Flight], p: &OperatorParams) -> f64 {
    let lapse: Vec<Vec<bool>> = flights.iter().map(lapse_ticks).collect();
    let decisions: Vec<Vec<usize>> = flights
        .iter()
        .zip(&lapse)
        .map(|(f, l)| decision_ticks(f.x.len(), l, p.refractory_ticks))
        .collect();
    let n: usize = decisions.iter().map(Vec::len).sum();
    if n == 0 {
        return f64::NAN;
    }
    score(flights, &decisions, p) as f64 / (2 * n) as f64
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::input::pilot::Pilot;

    /// Flights of operator `p` on a toy plant (a point falling from a hover, pushed by the main
    /// stick, turned by the side one): enough to tell the traits the fit reads from the sticks.
    fn flights(p: OperatorParams, n: u32) -> Vec<Flight> {
        let mut o = Operator::named(p, "t", 3);
        (0..n)
            .map(|k| {
                o.reset(u64::from(k) + 1);
                let mut x = [0.5, 2.0, 0.1, 0.0, 0.0, 0.0];
                let (mut xs, mut us) = (Vec::new(), Vec::new());
                // The trial's first tick has no row (as in `steps.csv`).
                for tick in 0..301 {
                    let u = o.command(&x);
                    if tick > 0 {
                        xs.push(x);
                        us.push(u);
                    }
                    let up = if u[0] > 0.0 { 12.0 } else { 0.0 };
                    let side = if u[1].abs() > 0.5 { u[1].signum() } else { 0.0 };
                    x[5] += -0.02 * 4.0 * side;
                    x[2] += 0.02 * x[5];
                    x[3] += 0.02 * (-up * x[2].sin());
                    x[4] += 0.02 * (up * x[2].cos() - 10.0);
                    x[0] += 0.02 * x[3];
                    x[1] += 0.02 * x[4];
                }
                Flight {
                    practice: k,
                    x: xs,
                    u: us,
                }
            })
            .collect()
    }

    #[test]
    fn the_sticks_give_back_the_traits_they_were_flown_with() {
        let truth = OperatorParams {
            delay_ticks: 2,
            refractory_ticks: 4,
            press: 0.8,
            lapse_rate: 0.03,
            lapse_ticks: 6,
            rest_tremor: 0.15,
            ..OperatorParams::default()
        };
        let f = flights(truth, 12);
        let fit = fit_pilot(
            "t",
            &f,
            &OperatorParams::default(),
            &[],
            Bootstrap {
                resamples: 20,
                seed: 1,
            },
        )
        .expect("ticks");
        let o = fit.operator;
        assert_eq!(o.refractory_ticks, 4);
        assert_eq!(o.press, 0.8);
        assert!((o.lapse_ticks as i64 - 6).abs() <= 1, "{}", o.lapse_ticks);
        assert!((o.lapse_rate - 0.03).abs() < 0.015, "{}", o.lapse_rate);
        assert!((o.rest_tremor - 0.15).abs() < 0.04, "{}", o.rest_tremor);
        assert!(fit.agreement > 0.8, "{}", fit.agreement);
        // Each fitted trait has an interval, the remnant none.
        let lead = fit.of("lead").expect("lead");
        assert!(lead.fitted && lead.ci90.0 <= lead.ci90.1);
        assert!(!fit.of("remnant").expect("remnant").fitted);
        // A held trait keeps the base's value.
        let held = fit_pilot(
            "t",
            &f,
            &OperatorParams::default(),
            &["press".into()],
            Bootstrap {
                resamples: 2,
                seed: 1,
            },
        )
        .expect("ticks");
        assert_eq!(held.operator.press, OperatorParams::default().press);
    }
}
