//! `mbsc calibrate`: the simulated participants fitted to people. With `--pilots`, each
//! pilot's operator traits and the population from them ([`traits`], [`hierarchy`]) and the fit
//! beside the pilots ([`beside`]); `--recover`, parameter recovery ([`recover`]). And in every
//! run: fit the operator population's centre and spreads to three of the paper's (or the
//! pilots') numbers by simulated minimum distance over whole simulated studies (Grazzini and Richiardi
//! 2015): success over the four blocks, the mean Online trial length, and the success ANOVA's
//! eta squared ([`crate::analysis::targets`]). Nothing else enters the objective; every other
//! finding stays a held-out prediction.
//!
//! The optimiser is CMA-ES (the `cmaes` crate) over the [`KNOBS`], each mapped to [0, 1]
//! (log-scaled where it spans decades). Every candidate is flown on the same replicate study
//! seeds (common random numbers), derived from `--seed` through `seed::calibration_seed`, a stream
//! of its own apart from those of `mbsc study --seed S` and `mbsc power --seed S`.
//!
//! CMA-ES is a deterministic function of its seed and the objective values it is told, so the
//! state is never stored: each finished candidate is a file `evaluations/gen-GGG-KK.json`
//! (written whole, then renamed into place), and every run replays the optimiser from the
//! start over those files until it meets a generation with candidates not yet flown. Those are
//! flown on `--threads` threads, or, with `--shard I/M`, only the ones with `K % M == I` (a job
//! array's task), and `--wait` makes such a task wait for the others before going on. The same
//! seed and budget give the same fit whatever the threads, shards and resumes.
//!
//! Layout of DIR: `calibrate.ron` (the parameters: shards and resumes must match),
//! `evaluations/`, `work/` (studies in flight), then `calibration.md`, `calibration.json`,
//! `fitted-scene.ron` and `convergence.png` once the budget is spent.
use crate::analysis::targets::{HeldOut, TargetFile};
use crate::error::{Error, Result};

mod adaptation;
mod beside;
mod evaluate;
pub(crate) mod hierarchy;
use evaluate::evaluate;
pub(crate) mod objective;
pub(crate) mod pilots;
pub(crate) mod recover;
mod sticks;
pub(crate) mod summary;
pub(crate) mod traits;

use crate::analysis::targets::Targets;
use crate::config::population::{OperatorPopulation, PopulationConfig};
use crate::experiment::command_folder::RunKind;
use crate::experiment::wait::Waiting;
use crate::experiment::{RunFolder, RunTarget, Wait};
use crate::study::spec::StudySetup;
pub(crate) use objective::{KNOBS, distance, means, population_at};
use serde::{Deserialize, Serialize};
use std::cell::RefCell;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// `mbsc calibrate`: `calibrate.ron`, `evaluations/`, `work/`, the summary.
pub(crate) const CALIBRATE_RUN: RunKind = RunKind {
    command: "calibrate",
    noun: "calibration",
    parameters: "calibrate.ron",
    entries: &[
        "evaluations",
        "work",
        "calibration.md",
        "calibration.json",
        "fitted-scene.ron",
        "population.ron",
        "*.png",
    ],
};

/// Everything a calibration needs. `setup` holds the scene (whose population must be
/// `Operators`: its values are the starting point), threads and the Expert model.
#[derive(Debug, Clone)]
pub(crate) struct CalibrateSpec {
    pub(crate) setup: StudySetup,
    pub(crate) participants: usize,
    pub(crate) replicates: u32,
    pub(crate) generations: usize,
    pub(crate) candidates: usize,
    /// CMA-ES's first step, in unit coordinates.
    pub(crate) sigma: f64,
    pub(crate) seed: u64,
    /// The run folder; a shard flies the candidates `k` of each generation with `k % M == I`.
    pub(crate) target: RunTarget,
    /// `--wait`: go on with the other shards' candidates once they are flown (`None`: stop
    /// when this shard's part of a generation is flown).
    pub(crate) wait: Option<Wait>,
    /// The numbers fitted (`--targets`; the paper's by default).
    pub(crate) targets: TargetFile,
    /// With `--pilots`: the pilots, each one's traits and the population built from them
    /// ([`hierarchy`]), written beside the fit as `population.ron`.
    pub(crate) pilots: Option<FittedPilots>,
}

/// A lab's pilots as read, and the population fitted to them one by one.
#[derive(Debug, Clone)]
pub(crate) struct FittedPilots {
    pub(crate) people: Vec<crate::analysis::report::Participant>,
    pub(crate) population: hierarchy::PopulationFile,
}

/// `evaluations/gen-GGG-KK.json`: one candidate flown.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub(crate) struct Evaluation {
    pub(crate) generation: usize,
    pub(crate) candidate: usize,
    /// The point in unit coordinates.
    pub(crate) x: Vec<f64>,
    pub(crate) population: OperatorPopulation,
    /// One per replicate study, in replicate order.
    pub(crate) replicates: Vec<Targets>,
    pub(crate) distance: f64,
    /// Per replicate study, the targets' held-out numbers as its simulated participants show
    /// them (`--pilots`; none for the paper's targets, which have none).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub(crate) held_out: Vec<Vec<HeldOut>>,
}

fn base_population(spec: &CalibrateSpec) -> Result<OperatorPopulation> {
    operator_population(spec.setup.scene())
}

/// The scene's population, which `mbsc calibrate` fits and starts from (and its recovery
/// draws its pilots from): it must be the operators'.
pub(crate) fn operator_population(
    scene: &crate::config::SceneConfig,
) -> Result<OperatorPopulation> {
    match scene.population {
        PopulationConfig::Operators(p) => Ok(p),
        PopulationConfig::NoisyExperts(_) => Err(Error::config(
            "mbsc calibrate fits the operator population: the scene's `population` must be `Operators(...)`",
        )),
    }
}

fn evaluation_dir(out: &Path) -> PathBuf {
    out.join("evaluations")
}

fn evaluation_file(out: &Path, g: usize, k: usize) -> PathBuf {
    evaluation_dir(out).join(format!("gen-{g:03}-{k:02}.json"))
}

/// Every finished evaluation in `out`, by (generation, candidate).
fn read_evaluations(out: &Path) -> Result<BTreeMap<(usize, usize), Evaluation>> {
    let dir = evaluation_dir(out);
    let mut all = BTreeMap::new();
    let Ok(entries) = std::fs::read_dir(&dir) else {
        return Ok(all);
    };
    for e in entries.filter_map(Result::ok) {
        let path = e.path();
        if path.extension().and_then(|x| x.to_str()) != Some("json") {
            continue;
        }
        let text = std::fs::read_to_string(&path).map_err(Error::io("read", &path))?;
        let ev: Evaluation = serde_json::from_str(&text).map_err(Error::in_file(&path))?;
        all.insert((ev.generation, ev.candidate), ev);
    }
    Ok(all)
}

/// Where the optimiser stands after replaying every evaluation on file.
pub(crate) struct Replay {
    /// Generations whose candidates are all flown, each with its candidates in order.
    pub(crate) generations: Vec<Vec<Evaluation>>,
    /// The first generation with candidates not yet flown: its index and every candidate's
    /// point (flown or not).
    pub(crate) pending: Option<(usize, Vec<Vec<f64>>)>,
    /// Once every generation is flown: CMA-ES's mean after the last one, the fit. The mean
    /// averages over the best half of each generation, so the noise of one lucky flight (the
    /// winner's curse of taking the best single candidate) does not choose it.
    pub(crate) mean: Option<Vec<f64>>,
}

/// The same point, to within rounding (the files hold the points in decimal).
fn same_point(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(p, q)| (p - q).abs() <= 1e-12)
}

/// Replays CMA-ES over the evaluations on file.
fn replay(
    spec: &CalibrateSpec,
    start: &[f64],
    done: &BTreeMap<(usize, usize), Evaluation>,
) -> Result<Replay> {
    let calls = RefCell::new(0usize);
    let missing: RefCell<Vec<(usize, Vec<f64>)>> = RefCell::new(Vec::new());
    let clash: RefCell<Option<String>> = RefCell::new(None);
    let lambda = spec.candidates;
    let objective = |x: &cmaes::DVector<f64>| -> f64 {
        let n = *calls.borrow();
        *calls.borrow_mut() += 1;
        let (g, k) = (n / lambda, n % lambda);
        let x: Vec<f64> = x.iter().copied().collect();
        match done.get(&(g, k)) {
            Some(ev) if same_point(&ev.x, &x) => ev.distance,
            Some(_) => {
                clash.borrow_mut().get_or_insert(format!(
                    "{} holds another point than this calibration's: it came from other parameters",
                    evaluation_file(&spec.target.out, g, k).display()
                ));
                0.0
            }
            None => {
                missing.borrow_mut().push((k, x));
                0.0
            }
        }
    };
    let mut cma = cmaes::CMAESOptions::new(start.to_vec(), spec.sigma)
        .population_size(lambda)
        .seed(spec.seed)
        .max_generations(spec.generations)
        .parallel_update(false)
        .build(objective)
        .map_err(|e| Error::config(format!("CMA-ES options: {e:?}")))?;
    let mut generations = Vec::new();
    for g in 0..spec.generations {
        let before = *calls.borrow();
        let ended = cma.next();
        if let Some(e) = clash.borrow_mut().take() {
            return Err(Error::stopped(e));
        }
        let points = *calls.borrow() - before;
        if !missing.borrow().is_empty() {
            // Every point of the generation, the flown ones from their files.
            let mut xs: Vec<Vec<f64>> = (0..points)
                .map(|k| done.get(&(g, k)).map(|e| e.x.clone()).unwrap_or_default())
                .collect();
            for (k, x) in missing.borrow_mut().drain(..) {
                xs[k] = x;
            }
            return Ok(Replay {
                generations,
                pending: Some((g, xs)),
                mean: None,
            });
        }
        generations.push((0..points).map(|k| done[&(g, k)].clone()).collect());
        if ended.is_some() {
            break;
        }
    }
    Ok(Replay {
        generations,
        pending: None,
        mean: Some(cma.mean().iter().copied().collect()),
    })
}

/// `DIR/calibrate.ron`: the run's parameters; a shard or a resume with other ones is refused.
#[derive(Serialize)]
struct CalibrateFile<'a> {
    participants: usize,
    replicates: u32,
    generations: usize,
    candidates: usize,
    sigma: f64,
    seed: u64,
    knobs: Vec<&'static str>,
    expert_model: &'a crate::learning::model_file::ModelSource,
    scene_blake3: String,
    scene: &'a crate::config::SceneConfig,
    /// The numbers fitted, when they are not the paper's (a calibration of the paper's numbers
    /// writes the file it wrote before targets were a file, and resumes one begun then).
    #[serde(skip_serializing_if = "Option::is_none")]
    targets: Option<&'a TargetFile>,
}

/// The candidates of generation `g` not on file, by the shard that flies them, for a wait's
/// message: "generation 1's candidates 1, 3 (shard 1/2)".
fn missing_of(
    spec: &CalibrateSpec,
    g: usize,
    done: &BTreeMap<(usize, usize), Evaluation>,
    n: usize,
) -> String {
    let mut by_shard: BTreeMap<String, Vec<String>> = BTreeMap::new();
    for k in (0..n).filter(|k| !done.contains_key(&(g, *k))) {
        by_shard
            .entry(spec.target.shard.owner_of(k).to_string())
            .or_default()
            .push(k.to_string());
    }
    let parts: Vec<String> = by_shard
        .into_iter()
        .map(|(s, ks)| format!("candidate(s) {} of shard {s}", ks.join(", ")))
        .collect();
    let what = if g == spec.generations {
        "the final mean".to_string()
    } else {
        format!("generation {g}'s {}", parts.join(", "))
    };
    format!("{what} in {}", evaluation_dir(&spec.target.out).display())
}

/// How to finish a calibration whose shard stopped: one process with `--resume` flies what is
/// missing.
const FINISH: &str =
    "finish the calibration from one process with the same command, --resume and no --shard";

/// How a call of [`run`] ended.
pub(crate) enum Ended {
    /// The budget is spent; the summary is written.
    Done(Box<summary::Fit>),
    /// This shard's part of generation `g` is flown; others' are missing.
    ShardDone { generation: usize, flown: usize },
}

/// Runs the calibration (or this shard's part of it) as far as it can go.
pub(crate) fn run(spec: &CalibrateSpec) -> crate::error::Result<Ended> {
    if spec.candidates < 4 {
        return Err(Error::config(format!(
            "--candidates must be at least 4 (got {}): CMA-ES needs a few points a generation",
            spec.candidates
        )));
    }
    let base = base_population(spec)?;
    let start: Vec<f64> = KNOBS
        .iter()
        .map(|k| k.to_unit((k.get)(&base)).clamp(0.0, 1.0))
        .collect();
    let file = CalibrateFile {
        participants: spec.participants,
        replicates: spec.replicates,
        generations: spec.generations,
        candidates: spec.candidates,
        sigma: spec.sigma,
        seed: spec.seed,
        knobs: KNOBS.iter().map(|k| k.name).collect(),
        expert_model: &spec.setup.expert.source,
        scene_blake3: spec.setup.scene().content_hash(),
        scene: spec.setup.scene(),
        targets: (!spec.targets.is_paper()).then_some(&spec.targets),
    };
    let folder = RunFolder::open(
        &CALIBRATE_RUN,
        &spec.target,
        &file,
        "a calibration with other parameters (size, replicates, budget, seed, model or scene)",
        spec.setup.expert_check(),
    )?;
    let (out, shard) = (&spec.target.out, spec.target.shard);
    std::fs::create_dir_all(evaluation_dir(out)).map_err(Error::io("create", out))?;
    let mut done = read_evaluations(out)?;
    if !done.is_empty() && !spec.target.resume && shard.is_whole() {
        return Err(Error::config(format!(
            "{} already holds evaluations; recorded results are never overwritten (finish a stopped calibration with --resume, or choose a new --out)",
            out.display()
        )));
    }
    // Every generation's candidates, then the final mean.
    let total = (spec.generations * spec.candidates) as u64 + 1;
    let bar = crate::terminal::progress_bar(
        spec.setup.progress,
        total,
        "{bar:40} {pos}/{len} candidates, {elapsed} so far, about {eta} left",
    );
    bar.set_position(done.len() as u64);
    // A wait for other shards' candidates, while one is under way.
    let mut waiting: Option<Waiting> = None;
    loop {
        let state = replay(spec, &start, &done)?;
        let Some((g, xs)) = state.pending else {
            // The fit: CMA-ES's final mean, flown as "generation" G's one candidate, by shard 0.
            let last = spec.generations;
            if !done.contains_key(&(last, 0)) {
                let mean = state.mean.clone().unwrap_or_default();
                if shard.index() == 0 {
                    evaluate(spec, &folder, &base, last, vec![(0, mean)], || bar.inc(1))?;
                } else if let Some(wait) = spec.wait {
                    let w = waiting.get_or_insert_with(|| Waiting::new(wait));
                    w.check(done.len(), &missing_of(spec, last, &done, 1), FINISH)?;
                } else {
                    bar.finish_and_clear();
                    return Ok(Ended::ShardDone {
                        generation: last,
                        flown: 0,
                    });
                }
                done = read_evaluations(out)?;
                continue;
            }
            let fitted = done[&(last, 0)].clone();
            if !same_point(&fitted.x, &state.mean.clone().unwrap_or_default()) {
                return Err(Error::config(format!(
                    "{} holds another point than this calibration's final mean: it came from other parameters",
                    evaluation_file(out, last, 0).display()
                )));
            }
            bar.finish_and_clear();
            let _ = std::fs::remove_dir(out.join("work"));
            // Shard 0 (or a run without shards) writes the summary; the others only report.
            let fit = summary::fit(&state.generations, fitted)?;
            if shard.index() == 0 && !out.join(summary::SUMMARY_LAST).exists() {
                folder.publish(summary::SUMMARY_LAST, |dir| {
                    summary::write(spec, dir, &base, &fit)
                })?;
            }
            return Ok(Ended::Done(Box::new(fit)));
        };
        let n = xs.len();
        let mine: Vec<(usize, Vec<f64>)> = xs
            .into_iter()
            .enumerate()
            .filter(|(k, _)| shard.owns(*k) && !done.contains_key(&(g, *k)))
            .collect();
        let flown = mine.len();
        evaluate(spec, &folder, &base, g, mine, || bar.inc(1))?;
        done = read_evaluations(out)?;
        let complete = |done: &BTreeMap<(usize, usize), Evaluation>| {
            (0..spec.candidates).all(|k| done.contains_key(&(g, k)))
        };
        if !complete(&done) {
            let Some(wait) = spec.wait else {
                bar.finish_and_clear();
                return Ok(Ended::ShardDone {
                    generation: g,
                    flown,
                });
            };
            // Another shard is flying the rest of this generation.
            let w = waiting.get_or_insert_with(|| Waiting::new(wait));
            while !complete(&done) {
                w.check(done.len(), &missing_of(spec, g, &done, n), FINISH)?;
                done = read_evaluations(out)?;
            }
        }
        bar.set_position(done.len() as u64);
    }
}
