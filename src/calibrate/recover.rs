//! `mbsc calibrate --recover SIZES`: parameter recovery (Wilson and Collins 2019, "Ten simple
//! rules for the computational modeling of behavioral data", rule 6). For each size N and
//! replicate, N simulated pilots are drawn from a known population (the scene's), flown
//! through the protocol as a study, and fitted as a lab's pilots are ([`super::traits`],
//! [`super::hierarchy`]); their recorded traits are the truth the fits are compared with.
//!
//! For each trait and size the report gives, over every pilot of every replicate, the
//! correlation of the fitted values with the true ones, the bias (fitted less true), and the
//! share of the pilots whose 90% interval holds the truth; and over the replicates, the
//! population's fitted centre and spread beside the known ones. A trait is called identifiable
//! when its correlation is at least [`MIN_CORRELATION`], and its intervals calibrated when
//! their coverage is at least [`MIN_COVERAGE`].
//!
//! Layout of DIR: `recover.ron` (the parameters), `studies/size-NNN-rep-RR.json` (one per
//! study fitted, written whole), `work/` (studies in flight), then `recovery.md` and
//! `recovery.json`.

use super::hierarchy::{PilotFitting, fit_population, spread_of};
use super::traits::{PilotFit, TRAITS, get, is_fitted};
use crate::analysis::report::{participant_dirs, read_study};
use crate::analysis::stats::{mean, pearson};
use crate::config::population::{OperatorParams, OperatorPopulation, ParticipantParams};
use crate::error::{Error, Result};
use crate::experiment::command_folder::RunKind;
use crate::experiment::{ParticipantRecord, RunFolder, RunTarget};
use crate::seed;
use crate::study::runner;
use crate::study::spec::{StudySetup, StudySpec};
use serde::{Deserialize, Serialize};
use std::fmt::Write;
use std::path::{Path, PathBuf};

/// `mbsc calibrate --recover`: `recover.ron`, `studies/`, `work/`, the report.
pub(crate) const RECOVER_RUN: RunKind = RunKind {
    command: "calibrate --recover",
    noun: "recovery",
    parameters: "recover.ron",
    entries: &["studies", "work", "recovery.md", "recovery.json"],
};

/// The report, written last.
const REPORT: &str = "recovery.md";

/// The least correlation with the truth of a trait called identifiable.
pub(crate) const MIN_CORRELATION: f64 = 0.5;
/// The least coverage of the 90% intervals of a trait called identifiable.
pub(crate) const MIN_COVERAGE: f64 = 0.75;

/// A recovery: the known population is the scene's.
#[derive(Debug, Clone)]
pub(crate) struct RecoverSpec {
    pub(crate) setup: StudySetup,
    pub(crate) sizes: Vec<usize>,
    pub(crate) replicates: u32,
    pub(crate) seed: u64,
    pub(crate) fitting: PilotFitting,
    pub(crate) target: RunTarget,
}

/// `DIR/recover.ron`.
#[derive(Serialize)]
struct RecoverFile<'a> {
    sizes: &'a [usize],
    replicates: u32,
    seed: u64,
    fitting: &'a PilotFitting,
    expert_model: &'a crate::learning::model_file::ModelSource,
    scene_blake3: String,
    scene: &'a crate::config::SceneConfig,
}

/// One pilot: the truth and the fit.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(crate) struct Recovered {
    pub(crate) truth: OperatorParams,
    pub(crate) fit: PilotFit,
}

/// `studies/size-NNN-rep-RR.json`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(crate) struct StudyRecovery {
    pub(crate) size: usize,
    pub(crate) replicate: u32,
    pub(crate) seed: u64,
    pub(crate) pilots: Vec<Recovered>,
    pub(crate) population: OperatorPopulation,
}

/// One trait at one size.
#[derive(Debug, Clone, Serialize)]
pub(crate) struct TraitRecovery {
    #[serde(rename = "trait")]
    pub(crate) name: String,
    pub(crate) size: usize,
    pub(crate) pilots: usize,
    /// `None`: the truth or the fits have no spread.
    pub(crate) correlation: Option<f64>,
    pub(crate) bias: f64,
    pub(crate) coverage: f64,
    /// Each pilot fitted as well as the population's spread of the trait lets it be told
    /// apart from the others: the correlation at least [`MIN_CORRELATION`].
    pub(crate) identifiable: bool,
    /// The 90% intervals hold the truth at least [`MIN_COVERAGE`] of the time.
    pub(crate) calibrated: bool,
    /// The known population's centre and spread (log scale where it spreads log-normally;
    /// `None`: spread otherwise), and the fitted population's, mean over the replicates.
    pub(crate) known_centre: f64,
    pub(crate) fitted_centre: f64,
    pub(crate) known_spread: Option<f64>,
    pub(crate) fitted_spread: Option<f64>,
}

fn study_file(out: &Path, size: usize, r: u32) -> PathBuf {
    out.join("studies")
        .join(format!("size-{size:03}-rep-{r:02}.json"))
}

fn work_folder(out: &Path, size: usize, r: u32) -> PathBuf {
    out.join("work").join(format!("size-{size:03}-rep-{r:02}"))
}

/// Runs this shard's studies not yet fitted, then writes the report once every study is there.
/// Returns (studies fitted now, studies in all).
pub(crate) fn run(spec: &RecoverSpec) -> Result<(usize, usize)> {
    let known = super::operator_population(spec.setup.scene())?;
    if let Some(&n) = spec.sizes.iter().find(|&&n| n < 4) {
        return Err(Error::config(format!(
            "--recover sizes must be at least 4 (got {n}): each General model needs three other participants (SPEC 8)"
        )));
    }
    let file = RecoverFile {
        sizes: &spec.sizes,
        replicates: spec.replicates,
        seed: spec.seed,
        fitting: &spec.fitting,
        expert_model: &spec.setup.expert.source,
        scene_blake3: spec.setup.scene().content_hash(),
        scene: spec.setup.scene(),
    };
    let folder = RunFolder::open(
        &RECOVER_RUN,
        &spec.target,
        &file,
        "a recovery with other parameters (sizes, replicates, seed, fitting, model or scene)",
        spec.setup.expert_check(),
    )?;
    let out = folder.out();
    std::fs::create_dir_all(out.join("studies")).map_err(Error::io("create", out))?;
    let all: Vec<(usize, u32)> = spec
        .sizes
        .iter()
        .flat_map(|&n| (0..spec.replicates).map(move |r| (n, r)))
        .collect();
    let total = all.len();
    let todo = folder.pending(all.clone(), |&(n, r)| study_file(out, n, r), |_| true)?;
    let bar = crate::terminal::progress_bar(
        spec.setup.progress,
        todo.len() as u64,
        "{bar:40} {pos}/{len} recovery studies, {elapsed} so far, about {eta} left",
    );
    let at_once =
        runner::studies_at_once(&spec.setup, spec.sizes.iter().copied().max().unwrap_or(4));
    for group in todo.chunks(at_once.max(1)) {
        let mut studies = Vec::new();
        for &(n, r) in group {
            let work = work_folder(out, n, r);
            if work.exists() {
                std::fs::remove_dir_all(&work).map_err(Error::io("clear", &work))?;
            }
            studies.push(StudySpec::new(
                spec.setup.quiet(),
                n,
                seed::recovery_seed(spec.seed, n, r),
                RunTarget::whole(&work),
            ));
        }
        runner::run_together(&studies)?;
        for &(n, r) in group {
            let work = work_folder(out, n, r);
            let result = fit_study(spec, &known, n, r, &work)?;
            let text = serde_json::to_string_pretty(&result).map_err(Error::stopped)?;
            folder.write_result(&study_file(out, n, r), &text)?;
            std::fs::remove_dir_all(&work).map_err(Error::io("remove", &work))?;
            bar.inc(1);
        }
    }
    bar.finish_and_clear();
    let _ = std::fs::remove_dir(out.join("work"));
    let done = all
        .iter()
        .filter(|&&(n, r)| study_file(out, n, r).exists())
        .count();
    if done == total && !out.join(REPORT).exists() {
        let studies = all
            .iter()
            .map(|&(n, r)| read_study_file(&study_file(out, n, r)))
            .collect::<Result<Vec<_>>>()?;
        folder.publish(REPORT, |dir| write_report(spec, &known, &studies, dir))?;
    }
    Ok((todo.len(), done))
}

fn read_study_file(path: &Path) -> Result<StudyRecovery> {
    let text = std::fs::read_to_string(path).map_err(Error::io("read", path))?;
    serde_json::from_str(&text).map_err(Error::in_file(path))
}

/// Fits the pilots of the study flown into `work`, each against the traits recorded for them.
fn fit_study(
    spec: &RecoverSpec,
    known: &OperatorPopulation,
    n: usize,
    r: u32,
    work: &Path,
) -> Result<StudyRecovery> {
    let dirs = participant_dirs(work)?;
    let people = read_study(&dirs)?;
    let truths = dirs
        .iter()
        .map(|d| match ParticipantRecord::read(d)?.params {
            Some(ParticipantParams::Operator(p)) => Ok(p),
            _ => Err(Error::stopped(format!(
                "{} records no operator's traits",
                d.display()
            ))),
        })
        .collect::<Result<Vec<_>>>()?;
    let fitting = PilotFitting {
        seed: seed::recovery_seed(spec.seed, n, r),
        ..spec.fitting.clone()
    };
    let fitted = fit_population(
        &people,
        known,
        &fitting,
        spec.setup.threads,
        format!("recovery study {r} of {n}"),
    )?;
    Ok(StudyRecovery {
        size: n,
        replicate: r,
        seed: seed::recovery_seed(spec.seed, n, r),
        pilots: truths
            .into_iter()
            .zip(fitted.pilots)
            .map(|(truth, fit)| Recovered { truth, fit })
            .collect(),
        population: fitted.population,
    })
}

/// Whether `t` is in `ci`, to within the rounding of the recorded sticks (`steps.csv` holds
/// them as 32-bit numbers).
fn within(t: f64, ci: (f64, f64)) -> bool {
    let slack = 1e-6 * t.abs().max(1.0);
    ci.0 - slack <= t && t <= ci.1 + slack
}

/// Every fitted trait at every size.
pub(crate) fn recovery_table(
    studies: &[StudyRecovery],
    known: &OperatorPopulation,
    sizes: &[usize],
    held: &[String],
) -> Vec<TraitRecovery> {
    let mut rows = Vec::new();
    for &n in sizes {
        let of_size: Vec<&StudyRecovery> = studies.iter().filter(|s| s.size == n).collect();
        let pilots: Vec<&Recovered> = of_size.iter().flat_map(|s| &s.pilots).collect();
        for &name in TRAITS.iter().filter(|t| is_fitted(t, held)) {
            let truth: Vec<f64> = pilots.iter().map(|p| get(&p.truth, name)).collect();
            let fitted: Vec<f64> = pilots.iter().map(|p| get(&p.fit.operator, name)).collect();
            let covered = pilots
                .iter()
                .zip(&truth)
                .filter(|(p, t)| p.fit.of(name).is_some_and(|f| within(**t, f.ci90)))
                .count();
            let correlation = pearson(&truth, &fitted);
            let coverage = covered as f64 / pilots.len().max(1) as f64;
            let bias = mean(
                &fitted
                    .iter()
                    .zip(&truth)
                    .map(|(f, t)| f - t)
                    .collect::<Vec<_>>(),
            );
            let centres: Vec<f64> = of_size
                .iter()
                .map(|s| get(&s.population.centre, name))
                .collect();
            let spreads: Option<Vec<f64>> = of_size
                .iter()
                .map(|s| spread_of(&s.population, name))
                .collect();
            rows.push(TraitRecovery {
                name: name.to_string(),
                size: n,
                pilots: pilots.len(),
                correlation,
                bias,
                coverage,
                identifiable: correlation.is_some_and(|c| c >= MIN_CORRELATION),
                calibrated: coverage >= MIN_COVERAGE,
                known_centre: get(&known.centre, name),
                fitted_centre: mean(&centres),
                known_spread: spread_of(known, name),
                fitted_spread: spreads.map(|v| mean(&v)),
            });
        }
    }
    rows
}

fn write_report(
    spec: &RecoverSpec,
    known: &OperatorPopulation,
    studies: &[StudyRecovery],
    dir: &Path,
) -> Result<()> {
    let rows = recovery_table(studies, known, &spec.sizes, &spec.fitting.held);
    let json = serde_json::to_string_pretty(&serde_json::json!({
        "known_population": known,
        "sizes": spec.sizes,
        "replicates": spec.replicates,
        "traits": rows,
    }))
    .map_err(Error::stopped)?;
    crate::bookkeeping::files::write_new_file(&dir.join("recovery.json"), &json)?;
    let mut md = String::from("# Parameter recovery\n\n");
    let _ = writeln!(
        md,
        "{} studies of each size ({}), seed {}: each study's simulated pilots drawn from the scene's known population, flown through the protocol, and fitted from their User Only trials as a lab's pilots are (each pilot's 90% interval from {} bootstrap resamples of their trials). Over every pilot of a size: the correlation of the fitted values with the true ones, the bias (fitted less true) and the share of 90% intervals that hold the truth. A trait is identifiable when the correlation is at least {MIN_CORRELATION}; its intervals are too narrow when they hold the truth less than {}% of the time.\n",
        spec.replicates,
        spec.sizes
            .iter()
            .map(|n| format!("N = {n}"))
            .collect::<Vec<_>>()
            .join(", "),
        spec.seed,
        spec.fitting.resamples,
        MIN_COVERAGE * 100.0
    );
    if !spec.fitting.held.is_empty() {
        let _ = writeln!(
            md,
            "Held at the known population's values, not fitted: {}.\n",
            spec.fitting.held.join(", ")
        );
    }
    md += "## Each pilot's traits\n\n| trait | N | pilots | correlation | bias | 90% coverage | identifiable |\n| --- | --- | --- | --- | --- | --- | --- |\n";
    for r in &rows {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {:+.4} | {:.0}%{} | {} |",
            r.name,
            r.size,
            r.pilots,
            r.correlation
                .map_or("undefined (no spread)".into(), |c| format!("{c:.2}")),
            r.bias,
            r.coverage * 100.0,
            if r.calibrated { "" } else { " (too narrow)" },
            if r.identifiable { "yes" } else { "no" }
        );
    }
    md += "\n## The population's centre and spread\n\nThe known population's against the one fitted from each study's pilots (mean over the studies; spreads of log-normally spread traits are of the log).\n\n| trait | N | known centre | fitted centre | known spread | fitted spread |\n| --- | --- | --- | --- | --- | --- |\n";
    let opt = |v: Option<f64>| v.map_or("-".into(), |v| format!("{v:.4}"));
    for r in &rows {
        let _ = writeln!(
            md,
            "| {} | {} | {:.4} | {:.4} | {} | {} |",
            r.name,
            r.size,
            r.known_centre,
            r.fitted_centre,
            opt(r.known_spread),
            opt(r.fitted_spread)
        );
    }
    md +=
        "\nThe remnant (observation noise) is never fitted: it stays at the population's value.\n";
    crate::bookkeeping::files::write_new_file(&dir.join(REPORT), &md)
}
