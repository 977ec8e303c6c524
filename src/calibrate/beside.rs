//! The pilots' fit beside the pilots (`mbsc calibrate --pilots`): a study of the population
//! fitted to them, flown through the pilots' protocol, and four figures of both: success by
//! condition, success by trial (in the blocks and in Online), the distribution of trial
//! lengths, and the report's ergodic metric by condition.

use super::pilots::{BLOCKS, session, share};
use crate::analysis::plots;
use crate::analysis::report::{Participant, Trial, participant_dirs, read_study};
use crate::analysis::targets::TargetFile;
use crate::config::population::OperatorPopulation;
use crate::config::{Condition, PopulationConfig};
use crate::error::{Error, Result};
use crate::experiment::RunTarget;
use crate::seed;
use crate::state::Phase;
use crate::study::spec::{StudySetup, StudySpec};
use std::fmt::Write;
use std::path::Path;

/// The fewest simulated participants flown beside the pilots.
pub(crate) const MIN_BESIDE: usize = 16;

/// Trial lengths are counted in bins this wide, ticks.
const LENGTH_BIN: usize = 50;

/// Flies a study of `population` (twice the pilots, at least [`MIN_BESIDE`]) into `work`
/// and reads it; the seed is a stream of the calibration's own.
pub(crate) fn fly(
    setup: &StudySetup,
    population: OperatorPopulation,
    pilots: usize,
    calibration_seed: u64,
    work: &Path,
) -> Result<Vec<Participant>> {
    let spec = StudySpec::new(
        setup
            .with_population(PopulationConfig::Operators(population))
            .quiet(),
        (2 * pilots).max(MIN_BESIDE),
        seed::mix64(calibration_seed ^ seed::BESIDE_STREAM),
        RunTarget::whole(work),
    );
    crate::study::runner::run_together(std::slice::from_ref(&spec))?;
    let people = read_study(&participant_dirs(work)?)?;
    std::fs::remove_dir_all(work).map_err(Error::io("remove", work))?;
    Ok(people)
}

/// Success share by trial number within the phase: the four blocks pooled, or Online.
fn success_by_trial(people: &[Participant], online: bool) -> Vec<(f64, f64)> {
    let mut counts: Vec<(u32, u32)> = Vec::new();
    for p in people {
        let mut by_phase: std::collections::BTreeMap<String, Vec<&Trial>> = Default::default();
        for t in session(p) {
            let wanted = match t.phase {
                Some(Phase::Block(_)) => !online,
                Some(Phase::Online) => online,
                _ => false,
            };
            if wanted {
                let phase = t.phase.map(Phase::label).unwrap_or_default();
                by_phase.entry(phase).or_default().push(t);
            }
        }
        for trials in by_phase.values_mut() {
            trials.sort_by_key(|t| t.index);
            for (k, t) in trials.iter().enumerate() {
                if counts.len() <= k {
                    counts.resize(k + 1, (0, 0));
                }
                counts[k].0 += u32::from(t.success());
                counts[k].1 += 1;
            }
        }
    }
    counts
        .iter()
        .enumerate()
        .filter(|(_, (_, n))| *n > 0)
        .map(|(k, (s, n))| ((k + 1) as f64, f64::from(*s) / f64::from(*n)))
        .collect()
}

/// Each participant's share of condition `c`'s block trials landed.
fn success_by_condition(people: &[Participant], c: Condition) -> Vec<f64> {
    people
        .iter()
        .filter_map(|p| {
            share(
                session(p)
                    .iter()
                    .filter(|t| t.condition == c && t.in_block()),
            )
        })
        .collect()
}

/// The ergodic metric of each of condition `c`'s block trials.
fn ergodicity(people: &[Participant], c: Condition) -> Vec<f64> {
    people
        .iter()
        .flat_map(|p| {
            session(p)
                .iter()
                .filter(|t| t.condition == c && t.in_block())
        })
        .map(Trial::ergodic)
        .filter(|v| v.is_finite())
        .collect()
}

/// A figure's boxes: `values` of each block condition, for the pilots and for the fit.
fn by_condition(
    sources: [(&str, &[Participant]); 2],
    values: fn(&[Participant], Condition) -> Vec<f64>,
) -> Vec<(String, Vec<f64>)> {
    BLOCKS
        .iter()
        .flat_map(|&c| {
            sources
                .iter()
                .map(move |(who, people)| (format!("{} {who}", short(c)), values(people, c)))
        })
        .collect()
}

/// A condition's short name under a figure's boxes.
fn short(c: Condition) -> &'static str {
    match c {
        Condition::UserOnly => "UO",
        Condition::Individual => "Ind.",
        Condition::General => "Gen.",
        Condition::Expert => "Exp.",
        _ => "",
    }
}

/// The share of the session's trials in each length bin.
fn length_distribution(people: &[Participant]) -> Vec<(f64, f64)> {
    let lengths: Vec<usize> = people
        .iter()
        .flat_map(|p| session(p).iter().map(|t| t.x.len()))
        .collect();
    let Some(&longest) = lengths.iter().max() else {
        return Vec::new();
    };
    let mut bins = vec![0u32; longest / LENGTH_BIN + 1];
    for l in &lengths {
        bins[l / LENGTH_BIN] += 1;
    }
    bins.iter()
        .enumerate()
        .map(|(b, n)| {
            (
                ((b * LENGTH_BIN) + LENGTH_BIN / 2) as f64,
                f64::from(*n) / lengths.len() as f64,
            )
        })
        .collect()
}

/// The figures into `dir`, and the section of `calibration.md` that shows them.
pub(crate) fn write(
    dir: &Path,
    pilots: &[Participant],
    targets: &TargetFile,
    fit: &[Participant],
    side_threshold: f64,
) -> Result<String> {
    let table = numbers_table(dir, targets, fit, side_threshold)?;
    let adaptation = super::adaptation::markdown(
        &super::adaptation::cut_trend(pilots),
        &super::adaptation::cut_trend(fit),
    );
    let sources = [("pilots", pilots), ("fit", fit)];
    plots::box_plot(
        &dir.join("pilots-success.png"),
        "Success by condition (each participant's share of the block): pilots and fit",
        "share of the block's trials landed",
        &by_condition(sources, success_by_condition),
        &[],
    )?;
    let mut series = Vec::new();
    for (who, people) in sources {
        series.push((
            format!("{who}: the blocks"),
            success_by_trial(people, false),
        ));
        series.push((format!("{who}: Online"), success_by_trial(people, true)));
    }
    plots::line_chart(
        &dir.join("pilots-success-by-trial.png"),
        "Success by trial: pilots and fit",
        "trial of the block (the four pooled) or of Online",
        "share of trials landed",
        &series,
    )?;
    plots::line_chart(
        &dir.join("pilots-trial-length.png"),
        "Trial lengths: pilots and fit",
        "ticks",
        "share of the session's trials",
        &[
            ("pilots".to_string(), length_distribution(pilots)),
            ("fit".to_string(), length_distribution(fit)),
        ],
    )?;
    plots::box_plot(
        &dir.join("pilots-ergodicity.png"),
        "Ergodic metric by condition (each block trial): pilots and fit",
        "ergodic metric of the trial's path",
        &by_condition(sources, ergodicity),
        &[],
    )?;
    Ok(format!(
        "## The fit beside the pilots\n\nThe {} pilots beside a study of {} simulated participants of the population fitted to them (`population.ron`), flown through the pilots' protocol (UO: User Only; Ind., Gen., Exp.: MDA with the Individual, General and Expert models).\n\n{table}\n![success by condition](pilots-success.png)\n\n![success by trial](pilots-success-by-trial.png)\n\n![trial lengths](pilots-trial-length.png)\n\n![ergodicity](pilots-ergodicity.png)\n\n{adaptation}",
        pilots.len(),
        fit.len()
    ))
}

/// The pilots' numbers against the study of their population's: the three the calibration
/// fits and the held-out ones, each with its standard error over the participants.
fn numbers_table(
    dir: &Path,
    targets: &TargetFile,
    fit: &[Participant],
    side_threshold: f64,
) -> Result<String> {
    let theirs = super::pilots::fitted_targets(dir, fit)?;
    let mut md = String::from(
        "| number | pilots (mean ± standard error) | the population's study (mean ± standard error) |\n| --- | --- | --- |\n",
    );
    let mine = [
        &targets.success,
        &targets.online_ticks,
        &targets.eta_squared,
    ];
    let names = [
        "success over the four blocks",
        "mean Online trial, ticks",
        "success ANOVA eta squared",
    ];
    for ((name, p), f) in names.iter().zip(mine).zip(&theirs) {
        let _ = writeln!(
            md,
            "| {name} | {:.3} ± {:.3} | {:.3} ± {:.3} |",
            p.value, p.scale, f.value, f.scale
        );
    }
    let held = super::pilots::held_out(fit, side_threshold);
    for p in &targets.held_out {
        if let Some(f) = held.iter().find(|h| h.name == p.name) {
            let _ = writeln!(
                md,
                "| held out: {} | {:.3} ± {:.3} | {:.3} ± {:.3} |",
                p.name, p.value, p.standard_error, f.value, f.standard_error
            );
        }
    }
    Ok(md)
}
