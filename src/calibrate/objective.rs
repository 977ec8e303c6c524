//! The calibration's objective, plain math: the fitted parameters ([`KNOBS`]) in a unit box,
//! and the simulated minimum distance of a candidate's replicate studies from the targets' three
//! numbers (the paper's by default: `assets/targets/paper.ron`).

use crate::analysis::targets::{TargetFile, Targets};
use crate::config::population::OperatorPopulation;

/// One fitted parameter of the operator population.
pub(crate) struct Knob {
    pub(crate) name: &'static str,
    pub(crate) lo: f64,
    pub(crate) hi: f64,
    /// Searched on a log scale.
    pub(crate) log: bool,
    pub(crate) get: fn(&OperatorPopulation) -> f64,
    pub(crate) set: fn(&mut OperatorPopulation, f64),
}

/// What the calibration moves: the novices' internal model (the lead), the people's spread of
/// it, how often their attention lapses, and how fast they dare descend. The rest of each
/// trait stays at its source's value (see `OperatorParams`).
pub(crate) const KNOBS: [Knob; 4] = [
    Knob {
        name: "centre.lead",
        lo: 0.05,
        hi: 2.0,
        log: true,
        get: |p| p.centre.lead,
        set: |p, v| p.centre.lead = v,
    },
    Knob {
        name: "lead_log_sd",
        lo: 0.0,
        hi: 1.2,
        log: false,
        get: |p| p.lead_log_sd,
        set: |p, v| p.lead_log_sd = v,
    },
    Knob {
        name: "centre.lapse_rate",
        lo: 1e-4,
        hi: 0.1,
        log: true,
        get: |p| p.centre.lapse_rate,
        set: |p, v| p.centre.lapse_rate = v,
    },
    Knob {
        name: "centre.descent_speed",
        lo: 0.1,
        hi: 4.0,
        log: false,
        get: |p| p.centre.descent_speed,
        set: |p, v| p.centre.descent_speed = v,
    },
];

impl Knob {
    pub(crate) fn to_unit(&self, v: f64) -> f64 {
        if self.log {
            (v.ln() - self.lo.ln()) / (self.hi.ln() - self.lo.ln())
        } else {
            (v - self.lo) / (self.hi - self.lo)
        }
    }
    pub(crate) fn value_at_unit(&self, u: f64) -> f64 {
        let u = u.clamp(0.0, 1.0);
        if self.log {
            (self.lo.ln() + u * (self.hi.ln() - self.lo.ln())).exp()
        } else {
            self.lo + u * (self.hi - self.lo)
        }
    }
}

/// The population at CMA-ES point `x` (in unit coordinates, clipped to the box).
pub(crate) fn population_at(base: &OperatorPopulation, x: &[f64]) -> OperatorPopulation {
    let mut p = *base;
    for (k, &u) in KNOBS.iter().zip(x) {
        (k.set)(&mut p, k.value_at_unit(u));
    }
    p
}

/// The replicate means of the three fitted numbers (`None` when no replicate has them).
pub(crate) fn means(reps: &[Targets]) -> [Option<f64>; 3] {
    let m = |f: fn(&Targets) -> Option<f64>| {
        let v: Vec<f64> = reps.iter().filter_map(f).collect();
        (!v.is_empty()).then(|| crate::analysis::stats::mean(&v))
    };
    [
        m(|t| t.success),
        m(|t| t.online_ticks),
        m(|t| t.eta_squared),
    ]
}

/// The simulated minimum distance: the squared differences from the targets' numbers, each in
/// units of its `scale` (the targets file's tolerance), plus how far `x` lies outside the unit
/// box. A number no replicate has counts as 10 units off.
pub(crate) fn distance(x: &[f64], reps: &[Targets], targets: &TargetFile) -> f64 {
    let fit: f64 = means(reps)
        .iter()
        .zip(targets.named())
        .map(|(m, (_, t))| m.map_or(100.0, |m| ((m - t.value) / t.scale).powi(2)))
        .sum();
    let outside: f64 = x.iter().map(|u| (u - u.clamp(0.0, 1.0)).powi(2)).sum();
    fit + 100.0 * outside
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn knobs_map_to_the_unit_box_and_back() {
        let base = OperatorPopulation::default();
        for k in &KNOBS {
            let v = (k.get)(&base);
            let u = k.to_unit(v);
            assert!((0.0..=1.0).contains(&u), "{} at {u}", k.name);
            assert!(
                (k.value_at_unit(u) - v).abs() < 1e-9 * v.abs().max(1.0),
                "{}",
                k.name
            );
            assert!((k.value_at_unit(-3.0) - k.lo).abs() < 1e-12, "{}", k.name);
            assert!((k.value_at_unit(7.0) - k.hi).abs() < 1e-12, "{}", k.name);
        }
        let x: Vec<f64> = KNOBS.iter().map(|k| k.to_unit((k.get)(&base))).collect();
        assert_eq!(population_at(&base, &x).centre.lead, base.centre.lead);
    }

    #[test]
    fn the_distance_is_zero_at_the_papers_numbers_and_grows_outside_the_box() {
        let paper = TargetFile::paper();
        let at = Targets {
            success: Some(paper.success.value),
            online_ticks: Some(paper.online_ticks.value),
            eta_squared: Some(paper.eta_squared.value),
            timeouts: 0.0,
            trials: 100,
        };
        assert!(distance(&[0.5; 4], &[at], &paper) < 1e-20);
        let off = Targets {
            success: Some(paper.success.value + 0.1),
            ..at
        };
        // Two replicates: the mean is 0.05 off, one unit.
        assert!((distance(&[0.5; 4], &[at, off], &paper) - 1.0).abs() < 1e-9);
        assert!((distance(&[1.5, 0.5, 0.5, 0.5], &[at], &paper) - 25.0).abs() < 1e-9);
        let none = Targets {
            online_ticks: None,
            ..at
        };
        assert!((distance(&[0.5; 4], &[none], &paper) - 100.0).abs() < 1e-9);
    }
}
