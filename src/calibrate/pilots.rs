//! Targets from a lab's own pilots (`mbsc calibrate --pilots DIR`): the three numbers the
//! calibration fits, computed from people's sessions as `mbsc report` reads them, each with its
//! standard error from the pilots' own spread, which the fit's distance then measures it in.
//! Beside them, the per-person numbers no fit enters (held out, to check the fit by).
//!
//! - Success over the four blocks: the pooled share of block trials (as `analysis::targets`
//!   computes a simulated study's); its standard error is that of the pilots' own shares.
//! - The mean Online trial, ticks: likewise, over the pilots' own means.
//! - The success ANOVA's eta squared: its standard error is the bootstrap's over the pilots
//!   (Efron and Tibshirani 1993), [`BOOTSTRAP_RESAMPLES`] resamples of them with replacement.
//!
//! Held out: User Only success in training and in data collection, the mean trial length, the
//! share of the introduction's ticks with the main and with a side engine firing, and the
//! share of trials that ended at the safety cap.

use crate::analysis::report::{Participant, Trial, read_study, whole_participants};
use crate::analysis::stats::{eta_squared, mean, standard_error};
use crate::analysis::targets::{HeldOut, Target, TargetFile, targets};
use crate::config::{Condition, ProtocolConfig, SceneConfig, Variant};
use crate::error::{Error, Result};
use crate::experiment::ParticipantRecord;
use crate::physics::lander_body::{main_power, side_power};
use crate::state::{Outcome, Phase};
use rand::RngExt;
use std::path::Path;

/// Resamples of the pilots for eta squared's standard error.
pub(crate) const BOOTSTRAP_RESAMPLES: usize = 2000;

/// The fewest pilots whose spread gives a standard error (two), and an ANOVA whose groups
/// each hold more than one value.
pub(crate) const MIN_PILOTS: usize = 2;

/// The four block conditions, in the ANOVA's order (as `analysis::targets`).
pub(super) const BLOCKS: [Condition; 4] = [
    Condition::UserOnly,
    Condition::Individual,
    Condition::General,
    Condition::Expert,
];

/// What a folder of pilots gives the calibration.
#[derive(Debug, Clone)]
pub(crate) struct Pilots {
    pub(crate) targets: TargetFile,
    /// The protocol the pilots flew (from their `participant.ron`): the one simulated.
    pub(crate) protocol: ProtocolConfig,
    pub(crate) count: usize,
    /// The pilots as read (their User Only trials give each one's traits).
    pub(crate) people: Vec<Participant>,
}

/// The pilots in `dir` (whole participants only, people's sessions: the completeness check and
/// reader of `mbsc report`), for a calibration on `scene`.
pub(crate) fn pilot_targets(dir: &Path, scene: &SceneConfig) -> Result<Pilots> {
    let (dirs, _) = whole_participants(dir, false)?;
    let records = dirs
        .iter()
        .map(|d| ParticipantRecord::read(d))
        .collect::<Result<Vec<_>>>()?;
    let protocol = one_protocol(dir, &records)?;
    for (d, r) in dirs.iter().zip(&records) {
        if let Some(tps) = r.ticks_per_second
            && (tps - scene.timing.ticks_per_second).abs() > 1e-9
        {
            return Err(Error::config(format!(
                "{} was flown at {tps} ticks per second and the scene runs {}: its trial lengths would be in other units; give the pilots' scene with --scene",
                d.display(),
                scene.timing.ticks_per_second
            )));
        }
    }
    let people: Vec<Participant> = read_study(&dirs)?
        .into_iter()
        .filter(|p| p.sessions.contains_key(&Variant::Nonlinear))
        .collect();
    if people.len() < MIN_PILOTS {
        return Err(Error::refused(format!(
            "{} holds {} whole pilot(s) with a nonlinear session; the targets' standard errors need at least {MIN_PILOTS}",
            dir.display(),
            people.len()
        )));
    }
    let [success, online_ticks, eta_squared] = fitted_targets(dir, &people)?;
    let targets = TargetFile {
        source: format!("{} pilots in {}", people.len(), dir.display()),
        column: "pilots".into(),
        success,
        online_ticks,
        eta_squared,
        held_out: held_out(&people, scene.engines.side_threshold),
    };
    Ok(Pilots {
        targets,
        protocol,
        count: people.len(),
        people,
    })
}

/// The three fitted numbers of the pilots (`dir` names them in messages), each with its
/// standard error as its scale.
pub(crate) fn fitted_targets(dir: &Path, people: &[Participant]) -> Result<[Target; 3]> {
    let n = people.len();
    let pooled = targets(people, Variant::Nonlinear);
    let success_each: Vec<f64> = people
        .iter()
        .filter_map(|p| share(session(p).iter().filter(|t| t.in_block())))
        .collect();
    let online_each: Vec<f64> = people
        .iter()
        .filter_map(|p| {
            let l: Vec<f64> = session(p)
                .iter()
                .filter(|t| t.phase == Some(Phase::Online))
                .map(|t| t.x.len() as f64)
                .collect();
            (!l.is_empty()).then(|| mean(&l))
        })
        .collect();
    let counts: Vec<[f64; 4]> = people.iter().map(|p| block_successes(session(p))).collect();
    let target = |name: &str, value: Option<f64>, se: Option<f64>, digits: usize| {
        let value = value.ok_or_else(|| {
            Error::refused(format!(
                "{}: the pilots' {name} cannot be computed (no such trials)",
                dir.display()
            ))
        })?;
        match se {
            Some(scale) if scale > 0.0 => Ok(Target {
                value,
                scale,
                shown: format!("{value:.digits$} ± {scale:.digits$} ({n} pilots)"),
            }),
            _ => Err(Error::refused(format!(
                "{}: the {n} pilots show no spread in {name}, so it has no standard error to fit it within; give a targets file with its tolerance (--targets)",
                dir.display()
            ))),
        }
    };
    Ok([
        target(
            "block success",
            pooled.success,
            standard_error(&success_each),
            3,
        )?,
        target(
            "the mean Online trial",
            pooled.online_ticks,
            standard_error(&online_each),
            1,
        )?,
        target(
            "success eta squared",
            pooled.eta_squared,
            bootstrap_eta_se(&counts),
            3,
        )?,
    ])
}

/// The protocol every pilot flew; pilots of different protocols are refused.
fn one_protocol(dir: &Path, records: &[ParticipantRecord]) -> Result<ProtocolConfig> {
    let first = records[0].protocol.clone();
    if records.iter().any(|r| r.protocol != first) {
        return Err(Error::refused(format!(
            "{}: the pilots flew different protocols (their participant.ron); calibrate on pilots of one protocol",
            dir.display()
        )));
    }
    Ok(first)
}

/// A pilot's nonlinear session.
/// A participant's nonlinear session (empty when they flew none).
pub(super) fn session(p: &Participant) -> &[Trial] {
    p.sessions.get(&Variant::Nonlinear).map_or(&[][..], |s| s)
}

/// Every trial a pilot flew, the introduction's and the sessions'.
fn all(p: &Participant) -> Vec<&Trial> {
    p.intro
        .iter()
        .chain(p.sessions.values().flatten())
        .collect()
}

/// The share of `trials` that succeeded (`None`: no trials).
pub(super) fn share<'a>(trials: impl Iterator<Item = &'a Trial>) -> Option<f64> {
    let (mut n, mut ok) = (0usize, 0usize);
    for t in trials {
        n += 1;
        ok += usize::from(t.success());
    }
    (n > 0).then(|| ok as f64 / n as f64)
}

/// A pilot's successes in each block condition.
fn block_successes(s: &[Trial]) -> [f64; 4] {
    BLOCKS.map(|c| {
        s.iter()
            .filter(|t| t.in_block() && t.condition == c && t.success())
            .count() as f64
    })
}

/// The bootstrap standard error of eta squared over the pilots (`None`: fewer than two
/// resamples gave one).
fn bootstrap_eta_se(counts: &[[f64; 4]]) -> Option<f64> {
    let mut rng = crate::seed::stream(0, crate::seed::PILOT_BOOTSTRAP_STREAM);
    let n = counts.len();
    let etas: Vec<f64> = (0..BOOTSTRAP_RESAMPLES)
        .filter_map(|_| {
            let pick: Vec<usize> = (0..n).map(|_| rng.random_range(0..n)).collect();
            let groups: Vec<Vec<f64>> = (0..4)
                .map(|c| pick.iter().map(|&i| counts[i][c]).collect())
                .collect();
            eta_squared(&groups)
        })
        .collect();
    // The standard deviation of the resampled statistic (not of their mean).
    standard_error(&etas).map(|se| se * (etas.len() as f64).sqrt())
}

/// One pilot's number (`None`: the pilot has no such trials).
type PerPilot = Box<dyn Fn(&Participant) -> Option<f64>>;

/// The held-out numbers of `people` (pilots, or a simulated study's participants): per person,
/// then their mean and its standard error.
pub(crate) fn held_out(people: &[Participant], side_threshold: f64) -> Vec<HeldOut> {
    let intro_success = |phase: Phase| {
        move |p: &Participant| share(p.intro.iter().filter(|t| t.phase == Some(phase)))
    };
    let engine_share = |fires: &dyn Fn(&[f64; 2]) -> bool, p: &Participant| {
        let u: Vec<&[f64; 2]> = p.intro.iter().flat_map(|t| &t.u).collect();
        (!u.is_empty()).then(|| u.iter().filter(|u| fires(u)).count() as f64 / u.len() as f64)
    };
    let per: [(&str, PerPilot); 6] = [
        (
            "User Only success in training",
            Box::new(intro_success(Phase::Training)),
        ),
        (
            "User Only success in data collection",
            Box::new(intro_success(Phase::DataCollection)),
        ),
        (
            "mean trial length, ticks (every trial)",
            Box::new(move |p| {
                let l: Vec<f64> = all(p).iter().map(|t| t.x.len() as f64).collect();
                (!l.is_empty()).then(|| mean(&l))
            }),
        ),
        (
            "share of the introduction's ticks with the main engine firing",
            Box::new(move |p| engine_share(&|u| main_power(u[0]).is_some(), p)),
        ),
        (
            "share of the introduction's ticks with a side engine firing",
            Box::new(move |p| engine_share(&|u| side_power(u[1], side_threshold).is_some(), p)),
        ),
        (
            "share of trials ending at the safety cap",
            Box::new(move |p| {
                let t = all(p);
                (!t.is_empty()).then(|| {
                    t.iter().filter(|t| t.outcome == Outcome::Timeout).count() as f64
                        / t.len() as f64
                })
            }),
        ),
    ];
    per.iter()
        .filter_map(|(name, f)| {
            let v: Vec<f64> = people.iter().filter_map(f).collect();
            (v.len() >= MIN_PILOTS).then(|| HeldOut {
                name: name.to_string(),
                value: mean(&v),
                standard_error: standard_error(&v).unwrap_or(0.0),
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bootstrap_is_zero_without_spread_and_grows_with_it() {
        let same = vec![[3.0, 5.0, 5.0, 6.0]; 6];
        assert_eq!(bootstrap_eta_se(&same), Some(0.0));
        let spread: Vec<[f64; 4]> = (0..8)
            .map(|i| {
                let k = f64::from(i % 4);
                [1.0 + k, 3.0 + k, 4.0, 6.0 - k]
            })
            .collect();
        let s = bootstrap_eta_se(&spread).unwrap();
        assert!(s > 0.01 && s < 0.5, "{s}");
        // The same pilots, the same draws: the same standard error.
        assert_eq!(bootstrap_eta_se(&spread), Some(s));
    }
}
