//! `mbsc power`: how many participants a study needs. For each replicate, one simulated study
//! of the largest size is run (its own population draw, from its own seed), and the report's
//! tests are applied to its first n participants for each size n; the summary ([`summary`])
//! counts how often each finding of the findings table held.
//!
//! Sizes are nested within a replicate (replicate r's first 8 participants are its first 8 of
//! 16), and replicates are independent of each other. A participant's General model comes from
//! the next `general_novices` participants of the largest study, who are simulated novices of
//! the same population whether or not they are among the first n.
//!
//! Layout of DIR: `power.ron` (the parameters: shards and resumes must match),
//! `replicates/replicate-XXXX.json` (one per finished replicate, written whole at its end),
//! `work/` (the replicates in flight, a few at a time, their sessions flown as one queue of
//! batches; each removed when it ends), then `power.md`, `power.json` and
//! the figures once every replicate is there.
use crate::error::{Error, Result};

use crate::calibrate::hierarchy::PopulationFile;
use crate::config::{Condition, Named, PopulationConfig};
mod online_curve;
mod sample_size;
pub(crate) mod summary;
mod uncertainty;

use crate::analysis::report::{
    self, Finding, FindingId, Participant, analyse, participant_dirs, read_study,
};
use crate::analysis::stats::{cohens_d, eta_squared};
use crate::analysis::targets::{Targets, targets};
use crate::experiment::command_folder::RunKind;
use crate::experiment::{RunFolder, RunTarget, parallel};
use crate::seed;
use crate::study::runner;
use crate::study::spec::{StudySetup, StudySpec};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// `mbsc power`: `power.ron`, `replicates/`, `work/`, the summary.
pub(crate) const POWER_RUN: RunKind = RunKind {
    command: "power",
    noun: "power run",
    parameters: "power.ron",
    entries: &["replicates", "work", "power.md", "power.json", "*.png"],
};

/// Everything a power run needs: the studies' setup (each replicate is a study of the largest
/// size from its own seed), the sizes, the replicates and the run folder (a shard runs the
/// replicates `r` with `r % M == I`).
#[derive(Debug, Clone)]
pub(crate) struct PowerSpec {
    pub(crate) setup: StudySetup,
    /// The sizes, ascending.
    pub(crate) sizes: Vec<usize>,
    pub(crate) replicates: u32,
    pub(crate) seed: u64,
    pub(crate) target: RunTarget,
    /// `--population`: the fitted population the participants are drawn from, replicate r
    /// from its draw r mod the draws (`None`: the scene's population).
    pub(crate) population: Option<PopulationFile>,
}

impl PowerSpec {
    /// The setup replicate `r` flies: the scene's, with `--population`'s draw for `r`.
    fn replicate_setup(&self, r: u32) -> StudySetup {
        match &self.population {
            Some(p) => self
                .setup
                .with_population(PopulationConfig::Operators(p.for_replicate(r))),
            None => self.setup.clone(),
        }
    }

    /// The population draws the replicates cycle through (0: none, the populations known).
    pub(crate) fn draws(&self) -> usize {
        self.population.as_ref().map_or(0, |p| p.draws.len())
    }
}

/// One finding's verdict in one replicate at one size (`None`: could not be computed).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub(crate) struct Verdict {
    pub(crate) section: String,
    /// The finding, in the file by its claim's words.
    #[serde(rename = "claim")]
    pub(crate) id: FindingId,
    pub(crate) paper: String,
    pub(crate) holds: Option<bool>,
}

/// An effect size in one replicate at one size (`None`: undefined on that data).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub(crate) struct Effect {
    pub(crate) name: String,
    pub(crate) value: Option<f64>,
}

/// What one replicate found at one size.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub(crate) struct AtSize {
    pub(crate) participants: usize,
    pub(crate) verdicts: Vec<Verdict>,
    pub(crate) effects: Vec<Effect>,
    /// The population numbers of the main variant (the calibration's targets).
    #[serde(default)]
    pub(crate) targets: Option<Targets>,
    /// The main variant's Online success by trial and the offline level it is compared with
    /// (`None`: no Online or offline trials; absent from replicates older than the field).
    #[serde(default)]
    pub(crate) online: Option<report::OnlineCurve>,
}

/// `replicates/replicate-XXXX.json`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub(crate) struct Replicate {
    pub(crate) replicate: u32,
    pub(crate) seed: u64,
    pub(crate) sizes: Vec<AtSize>,
}

/// Where replicate `r`'s study flies (removed once the replicate is written).
fn work_folder(out: &Path, r: u32) -> PathBuf {
    out.join("work").join(format!("replicate-{r:04}"))
}

fn replicate_file(out: &Path, r: u32) -> PathBuf {
    out.join("replicates")
        .join(format!("replicate-{r:04}.json"))
}

/// The effect sizes of the main variant's families: eta squared of each ANOVA, and Cohen's d
/// of each Koopman condition's success against User Only.
fn effects(a: &report::Analysis) -> Vec<Effect> {
    let Some(r) = a
        .results
        .iter()
        .find(|r| r.variant == crate::config::Variant::Nonlinear)
        .or(a.results.first())
    else {
        return Vec::new();
    };
    let eta = |name: &str, f: &report::family::Family| Effect {
        name: format!("eta squared: {name}"),
        value: eta_squared(&f.groups.iter().map(|g| g.1.clone()).collect::<Vec<_>>()),
    };
    let mut out = vec![
        eta("success", &r.success),
        eta("ergodicity, all trajectories", &r.ergodic[0]),
        eta("ergodicity, unsuccessful", &r.ergodic[1]),
        eta("ergodicity, successful", &r.ergodic[2]),
        eta("agreement, main", &r.agreement[0]),
        eta("agreement, side", &r.agreement[1]),
        eta("Online's first ten", &r.online_first),
        eta("Online's last ten", &r.online_last),
    ];
    let group = |c: Condition| r.success.groups.iter().find(|g| g.0 == c).map(|g| &g.1);
    for c in report::SOURCES {
        out.push(Effect {
            name: format!("Cohen's d: success, {c} vs user-only"),
            value: group(c)
                .zip(group(Condition::UserOnly))
                .and_then(|(a, b)| cohens_d(a, b)),
        });
    }
    out
}

fn verdicts(rows: &[Finding]) -> Vec<Verdict> {
    rows.iter()
        .map(|f| Verdict {
            section: f.id.section().to_string(),
            id: f.id,
            paper: f.paper.clone(),
            holds: f.holds,
        })
        .collect()
}

/// Replicate `r`'s study: the largest size, from the replicate's seed, into `work`.
fn replicate_study(spec: &PowerSpec, r: u32, work: &Path) -> Result<StudySpec> {
    let largest = *spec.sizes.last().ok_or_else(|| Error::config("no sizes"))?;
    let seed = seed::power_replicate_seed(spec.seed, r);
    Ok(StudySpec::new(
        spec.replicate_setup(r).quiet(),
        largest,
        seed,
        RunTarget::whole(work),
    ))
}

/// Analyses replicate `r`'s study (flown into `work`) at every size, on `threads` threads.
fn analyse_replicate(spec: &PowerSpec, r: u32, work: &Path, threads: usize) -> Result<Replicate> {
    let dirs = participant_dirs(work)?;
    let everyone = read_study(&dirs)?;
    let sizes = analyse_sizes(&everyone, &spec.sizes, &spec.setup.variants, threads)?;
    Ok(Replicate {
        replicate: r,
        seed: seed::power_replicate_seed(spec.seed, r),
        sizes,
    })
}

/// The report's tests on the first `n` participants for each size `n`, on up to `threads`
/// threads, the largest size first (it takes longest); the results in the order of `sizes`.
fn analyse_sizes(
    everyone: &[Participant],
    sizes: &[usize],
    variants: &[crate::config::Variant],
    threads: usize,
) -> Result<Vec<AtSize>> {
    let slots: Vec<Mutex<Option<AtSize>>> = sizes.iter().map(|_| Mutex::new(None)).collect();
    // The sizes are ascending: the queue takes them from the largest.
    parallel((0..sizes.len()).rev().collect(), threads, |i| {
        let n = sizes[i];
        let people = &everyone[..n.min(everyone.len())];
        let a = analyse(people, variants, None)?;
        let main = variants
            .iter()
            .find(|v| **v == crate::config::Variant::Nonlinear)
            .or(variants.first());
        *slots[i].lock().expect("slot") = Some(AtSize {
            participants: n,
            verdicts: verdicts(&a.rows),
            effects: effects(&a),
            targets: main.map(|&v| targets(people, v)),
            online: main
                .and_then(|&v| a.results.iter().find(|r| r.variant == v))
                .and_then(report::OnlineCurve::of),
        });
        Ok(())
    })?;
    Ok(slots
        .into_iter()
        .map(|m| m.into_inner().expect("slot").expect("every size analysed"))
        .collect())
}

/// `DIR/power.ron`: the run's parameters; a shard or a resume with other ones is refused.
#[derive(Serialize)]
struct PowerFile<'a> {
    sizes: &'a [usize],
    replicates: u32,
    seed: u64,
    variants: Vec<&'static str>,
    expert_model: &'a crate::learning::model_file::ModelSource,
    scene_blake3: String,
    scene: &'a crate::config::SceneConfig,
    /// `--population`'s draws, which replicate r takes in turn (absent without draws: a
    /// population given as known is the scene's, and the file is as a `--scene` run's).
    #[serde(skip_serializing_if = "Option::is_none")]
    population_draws: Option<&'a [crate::config::population::OperatorPopulation]>,
}

/// Reads a finished replicate's file.
pub(crate) fn read_replicate(path: &Path) -> Result<Replicate> {
    let text = std::fs::read_to_string(path).map_err(Error::io("read", path))?;
    serde_json::from_str(&text).map_err(Error::in_file(path))
}

/// Runs this shard's replicates that are not done yet, then publishes the summary if every
/// replicate is there (shards finishing at once agree on it). Returns (replicates run now,
/// replicates done in all).
pub(crate) fn run(spec: &PowerSpec) -> crate::error::Result<(u32, u32)> {
    // A population without draws is a scene's population: the run is that scene's.
    let known = spec
        .population
        .as_ref()
        .filter(|p| p.draws.is_empty())
        .map(|p| {
            spec.setup
                .with_population(PopulationConfig::Operators(p.population))
        });
    let setup = known.as_ref().unwrap_or(&spec.setup);
    let file = PowerFile {
        sizes: &spec.sizes,
        replicates: spec.replicates,
        seed: spec.seed,
        variants: setup.variants.iter().map(|v| v.as_str()).collect(),
        expert_model: &setup.expert.source,
        scene_blake3: setup.scene().content_hash(),
        scene: setup.scene(),
        population_draws: spec
            .population
            .as_ref()
            .filter(|p| !p.draws.is_empty())
            .map(|p| &p.draws[..]),
    };
    let folder = RunFolder::open(
        &POWER_RUN,
        &spec.target,
        &file,
        "a power run with other parameters (sizes, replicates, seed, variant, model or scene)",
        setup.expert_check(),
    )?;
    let out = folder.out();
    std::fs::create_dir_all(out.join("replicates")).map_err(Error::io("create", out))?;
    // A replicate's file is written whole at its end: one on file is done.
    let todo = folder.pending(
        (0..spec.replicates).collect(),
        |&r| replicate_file(out, r),
        |_| true,
    )?;
    let bar = crate::terminal::progress_bar(
        setup.progress,
        todo.len() as u64,
        "{bar:40} {pos}/{len} replicates, {elapsed} so far, about {eta} left",
    );
    // Replicates fly several at a time, their sessions packed into one queue of batches
    // (`runner::run_together`); each is then analysed and written whole, and its study removed.
    let largest = spec.sizes.last().copied().unwrap_or(1);
    for group in todo.chunks(runner::studies_at_once(setup, largest)) {
        let mut studies = Vec::new();
        for &r in group {
            let work = work_folder(out, r);
            // A replicate stopped in flight left its study behind: it is run again from the start.
            if work.exists() {
                std::fs::remove_dir_all(&work).map_err(Error::io("clear", &work))?;
            }
            studies.push(replicate_study(spec, r, &work)?);
        }
        runner::run_together(&studies)?;
        let threads = (setup.threads / group.len()).max(1);
        parallel(group.to_vec(), setup.threads, |r| {
            let work = work_folder(out, r);
            let result = analyse_replicate(spec, r, &work, threads)?;
            let text = serde_json::to_string_pretty(&result).map_err(Error::stopped)?;
            folder.write_result(&replicate_file(out, r), &text)?;
            std::fs::remove_dir_all(&work).map_err(Error::io("remove", &work))?;
            bar.inc(1);
            Ok(())
        })?;
    }
    bar.finish_and_clear();
    // The work folder is empty once no replicate is in flight (another shard may still use it).
    let _ = std::fs::remove_dir(out.join("work"));
    let done = (0..spec.replicates)
        .filter(|&r| replicate_file(out, r).exists())
        .count() as u32;
    if done == spec.replicates && !out.join(summary::SUMMARY_LAST).exists() {
        folder.publish(summary::SUMMARY_LAST, |dir| {
            summary::write(
                out,
                dir,
                &spec.sizes,
                spec.replicates,
                |reps| {
                    let draws = spec.draws();
                    (draws > 0).then(|| uncertainty::sample_sizes(reps, &spec.sizes, draws))
                },
                &setup.scene().notices(),
            )
        })?;
    }
    Ok((todo.len() as u32, done))
}
