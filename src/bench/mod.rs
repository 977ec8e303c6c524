//! `mbsc bench`: times the hot paths on the Box2D demo data and prints one JSON object per
//! line, `{"name": ..., "us_per_op": ..., "ops": ...}`.
use crate::error::{Error, Result};

pub mod floor;
mod stage_clock;

use crate::app::{self, RunSpec};
use crate::autonomy::lqr::lqr_gain;
use crate::autonomy::planner::Planner;
use crate::autonomy::state_space::StateSpace;
use crate::config::AutonomyConfig;
use crate::config::Basis;
use crate::config::Condition;
use crate::config::PlannerKind;
use crate::config::Variant;
use crate::config::{Named, SceneConfig};
use crate::input::roster::{ScriptedPilot, scripted_pilot};
use crate::learning::data::{Trajectory, for_each_transition, read_trajectories};
use crate::learning::koopman::{Koopman, OnlineKoopman, fit_trajectories};
use crate::learning::model_file::LearnedModel;
use std::hint::black_box;
use std::path::PathBuf;
use std::time::Instant;
use strum::VariantArray;

/// The demo data, `assets/data/box2d_novice_demo.csv` (see [`crate::asset_path`]).
pub fn demo_data_path() -> PathBuf {
    crate::asset_path("assets/data/box2d_novice_demo.csv")
}

fn report(name: &str, ops: u64, us_per_op: f64, stages: Option<Vec<(&str, f64)>>) {
    let mut line = serde_json::json!({ "name": name, "us_per_op": us_per_op, "ops": ops });
    if let Some(stages) = stages {
        line["stages_us"] = serde_json::json!(stages);
    }
    crate::terminal::say(&format!("{line}\n"));
}

/// Batches a timing is split into; the median batch is reported, so that a moment of a busy
/// machine does not count.
const BATCHES: u64 = 9;

fn time(name: &str, ops: u64, w: Workload) {
    let Workload {
        mut step, stages, ..
    } = w;
    // Warm up on a tenth, then time the batches.
    for i in 0..ops / 10 {
        step(i);
    }
    let per = (ops / BATCHES).max(1);
    let inside = || {
        stages
            .as_ref()
            .and_then(|s| s.lock().ok().map(|n| n.clone()))
            .unwrap_or_default()
    };
    // Each batch's wall time, and the time each stage of the tick took in it (nanoseconds).
    let mut batches: Vec<(f64, Vec<u64>)> = (0..BATCHES)
        .map(|b| {
            let (t0, before) = (Instant::now(), inside());
            for i in b * per..(b + 1) * per {
                step(i);
            }
            let wall = t0.elapsed().as_secs_f64();
            let after = inside();
            (
                wall,
                after.iter().zip(&before).map(|(a, b)| a - b).collect(),
            )
        })
        .collect();
    batches.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (wall, in_stages) = &batches[batches.len() / 2];
    let us = |s: f64| s * 1e6 / per as f64;
    // The median batch's stages, and what its operations spent outside them.
    let stages = stages.is_some().then(|| {
        let mut rows: Vec<(&str, f64)> = stage_clock::names()
            .into_iter()
            .zip(in_stages)
            .map(|(name, ns)| (name, us(*ns as f64 * 1e-9)))
            .collect();
        let tick: f64 = rows.iter().map(|r| r.1).sum();
        rows.push(("outside-the-tick", us(*wall) - tick));
        rows
    });
    report(name, per * BATCHES, us(*wall), stages);
}

fn states(data: &[Trajectory]) -> Vec<[f64; 6]> {
    data.iter().flat_map(|t| t.x.iter().copied()).collect()
}

/// The benchmarks, in the order `mbsc bench` runs them; `--only` matches their names.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    strum::IntoStaticStr,
    strum::EnumString,
    strum::VariantArray,
    strum::Display,
)]
#[strum(serialize_all = "kebab-case")]
pub enum Benchmark {
    /// One control of the study's SAC.
    Sac,
    /// One control of Ansari and Murphey's SAC.
    SacClassic,
    /// The LQR gain of the linear model.
    LqrGain,
    /// One recursive least-squares step of the Online learner.
    OnlineUpdate,
    /// A fit of the nonlinear model on 5,000 transitions.
    #[strum(serialize = "fit-5000")]
    Fit5000,
    /// One tick of the headless app under User Only.
    PhysicsTick,
    /// The same tick recorded as the game records a person: each tick's row handed to the
    /// operating system as it is flown, synced to the device once a second (the cost of
    /// crash-consistent recording is this less `physics-tick`).
    RecordedTick,
    /// One tick under Expert Koopman: physics, SAC, MDA, bookkeeping.
    FullTick,
    /// Rapier's own step of the same lander outside Bevy ([`floor`]): the floor under
    /// `physics-tick`.
    RapierStep,
    /// The same step in 64 such worlds, one after another: the floor with a batch's memory
    /// traffic (64 worlds do not stay in the caches as one does).
    #[strum(serialize = "rapier-step-64")]
    RapierStep64,
    /// One lander's share of a tick of an App that flies 1, 4, 16 or 64 landers at once under
    /// User Only (the schedule's fixed cost shared by the batch). `mbsc bench` also
    /// gives the time of each stage of the tick, `stages_us` ([`stage_clock`]).
    #[strum(serialize = "batched-tick-1")]
    BatchedTick1,
    #[strum(serialize = "batched-tick-4")]
    BatchedTick4,
    #[strum(serialize = "batched-tick-16")]
    BatchedTick16,
    #[strum(serialize = "batched-tick-64")]
    BatchedTick64,
    /// The same under Expert Koopman (SAC and MDA).
    #[strum(serialize = "batched-full-tick-1")]
    BatchedFullTick1,
    #[strum(serialize = "batched-full-tick-4")]
    BatchedFullTick4,
    #[strum(serialize = "batched-full-tick-16")]
    BatchedFullTick16,
    #[strum(serialize = "batched-full-tick-64")]
    BatchedFullTick64,
}

impl Benchmark {
    /// A batched tick's landers per App, and whether they fly under SAC and MDA.
    fn batched(self) -> Option<(usize, bool)> {
        use Benchmark::*;
        Some(match self {
            BatchedTick1 => (1, false),
            BatchedTick4 => (4, false),
            BatchedTick16 => (16, false),
            BatchedTick64 => (64, false),
            BatchedFullTick1 => (1, true),
            BatchedFullTick4 => (4, true),
            BatchedFullTick16 => (16, true),
            BatchedFullTick64 => (64, true),
            _ => return None,
        })
    }
}

impl crate::config::Named for Benchmark {}

/// What the benchmarks run on: the Box2D demo data and the models fitted on it.
pub struct Fixtures {
    path: PathBuf,
    data: Vec<Trajectory>,
    xs: Vec<[f64; 6]>,
    cfg: AutonomyConfig,
    nonlinear: Koopman,
    linear: Koopman,
    dt: f64,
}

impl Fixtures {
    pub fn load() -> Result<Self> {
        let path = demo_data_path();
        let data = read_trajectories(&path)?;
        Ok(Self {
            xs: states(&data),
            cfg: AutonomyConfig::default(),
            nonlinear: fit_trajectories(Basis::Nonlinear, &data, 0.3),
            linear: fit_trajectories(Basis::Linear, &data, 0.3),
            dt: SceneConfig::default().physics.dt,
            path,
            data,
        })
    }

    fn samples(&self, basis: Basis) -> Vec<(Vec<f64>, Vec<f64>)> {
        let mut samples = Vec::new();
        for_each_transition(basis, &self.data, 0.3, |a, b| {
            samples.push((a.to_vec(), b.to_vec()))
        });
        samples
    }
}

/// A scratch folder under the system's temporary folder, removed when dropped.
struct Scratch(PathBuf);

impl Scratch {
    fn new() -> Self {
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos());
        Self(std::env::temp_dir().join(format!("mbsc-bench-{}-{nanos}", std::process::id())))
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// One benchmark ready to run: `step(i)` is its operation `i`, and `ops` how many `mbsc bench`
/// times at `--scale 1`.
pub struct Workload {
    pub ops: f64,
    pub step: Box<dyn FnMut(u64)>,
    /// The time each stage of the tick took, summed over the operations (a batched tick's:
    /// `mbsc bench` reports them per operation, from the same batch as the wall time).
    pub stages: Option<stage_clock::StageNanos>,
}

/// Benchmark `b` set up on `fx` (the setup is not timed).
pub fn workload(b: Benchmark, fx: &Fixtures) -> Workload {
    let work = |ops: f64, step: Box<dyn FnMut(u64)>| Workload {
        ops,
        step,
        stages: None,
    };
    match b {
        Benchmark::Sac | Benchmark::SacClassic => {
            let c = AutonomyConfig {
                nonlinear_planner: if b == Benchmark::Sac {
                    PlannerKind::Sac
                } else {
                    PlannerKind::SacClassic
                },
                handover: false,
                ..fx.cfg.clone()
            };
            let mut p = Planner::new(&c, Variant::Nonlinear, fx.dt, &fx.nonlinear, None);
            let xs = fx.xs.clone();
            work(
                200_000.0,
                Box::new(move |i| {
                    black_box(p.control(black_box(&xs[i as usize % xs.len()])));
                }),
            )
        }
        Benchmark::LqrGain => {
            let ss = StateSpace::from_koopman(&fx.linear);
            let cfg = fx.cfg.clone();
            work(
                20_000.0,
                Box::new(move |_| {
                    black_box(lqr_gain(
                        black_box(&ss.a),
                        &ss.b0,
                        &cfg.lqr_q,
                        &cfg.lqr_r,
                        cfg.lqr_tolerance,
                        cfg.lqr_max_iterations,
                    ));
                }),
            )
        }
        Benchmark::OnlineUpdate => {
            let samples = fx.samples(Basis::Nonlinear);
            let mut online = OnlineKoopman::new(Koopman::new(Basis::Nonlinear));
            let mut i = 0;
            while !online.is_recursive() && i < samples.len() {
                online.update(&samples[i].0, &samples[i].1);
                i += 1;
            }
            work(
                500_000.0,
                Box::new(move |k| {
                    let (a, b) = &samples[k as usize % samples.len()];
                    online.update(black_box(a), black_box(b));
                }),
            )
        }
        Benchmark::Fit5000 => {
            let mut samples = fx.samples(Basis::Nonlinear);
            samples.truncate(5000);
            work(
                200.0,
                Box::new(move |_| {
                    let mut m = Koopman::new(Basis::Nonlinear);
                    for (a, b) in &samples {
                        m.accumulate(a, b);
                    }
                    m.fit();
                    black_box(&m);
                }),
            )
        }
        Benchmark::PhysicsTick | Benchmark::RecordedTick | Benchmark::FullTick => {
            let scene = SceneConfig::default();
            let spec = tick_spec(fx, &scene, 1, b == Benchmark::FullTick);
            let mut a = app::headless_app(&spec);
            app::set_pilot(&mut a, scripted_pilot(ScriptedPilot::Expert, &scene));
            let scratch = (b == Benchmark::RecordedTick).then(Scratch::new);
            if let Some(s) = &scratch {
                let w = crate::bookkeeping::writer::RunWriter::create_for_person(&s.0.join("run"))
                    .expect("a scratch folder for the recorded tick");
                app::set_writer(&mut a, w);
            }
            work(
                50_000.0,
                Box::new(move |_| {
                    let _keep = &scratch;
                    a.update();
                }),
            )
        }
        Benchmark::RapierStep | Benchmark::RapierStep64 => {
            // One world, or 64 (seeded as `batched-tick-64`'s landers) stepped in turn.
            let worlds = if b == Benchmark::RapierStep { 1 } else { 64 };
            let scene = SceneConfig::default();
            let mut fs: Vec<_> = (1..=worlds)
                .map(|seed| floor::RapierFloor::new(&scene, seed))
                .collect();
            work(
                200_000.0,
                Box::new(move |i| fs[(i % worlds) as usize].step()),
            )
        }
        _ => {
            let (landers, full) = b.batched().expect("every other benchmark is matched above");
            let scene = SceneConfig::default();
            let mut stages = None;
            let mut a = app::headless_batch_app(&scene, |a| stages = Some(stage_clock::add(a)));
            for k in 0..landers {
                let spec = tick_spec(fx, &scene, 1 + k as u64, full);
                app::spawn_scripted_lander(a.world_mut(), &spec, ScriptedPilot::Expert);
            }
            // Operation i is one lander's tick: the App ticks every `landers` operations.
            let n = landers as u64;
            Workload {
                stages,
                ..work(
                    50_000.0,
                    Box::new(move |i| {
                        if i % n == 0 {
                            app::tick_batch(&mut a);
                        }
                    }),
                )
            }
        }
    }
}

/// A headless tick's run: endless trials seeded `seed`, under Expert Koopman on the demo
/// data's model (`full`) or User Only.
fn tick_spec(fx: &Fixtures, scene: &SceneConfig, seed: u64, full: bool) -> RunSpec {
    let mut spec = RunSpec::new(scene.clone(), seed, None);
    spec.condition = if full {
        Condition::Expert
    } else {
        Condition::UserOnly
    };
    spec.models.insert(
        Condition::Expert,
        LearnedModel::new(
            fx.nonlinear.clone(),
            Some(fx.linear.clone()),
            fx.dt,
            vec![fx.path.display().to_string()],
        ),
        "bench",
    );
    spec
}

/// `mbsc bench`: every benchmark whose name contains `only`, `scale` times its operations.
pub fn run(only: Option<&str>, scale: f64) -> Result<()> {
    if !(scale.is_finite() && scale > 0.0) {
        return Err(Error::config(format!("--scale must be > 0 (got {scale})")));
    }
    let chosen: Vec<Benchmark> = Benchmark::VARIANTS
        .iter()
        .copied()
        .filter(|b| only.is_none_or(|o| b.as_str().contains(o)))
        .collect();
    if chosen.is_empty() {
        return Err(Error::config(format!(
            "--only `{}` names no benchmark; the benchmarks are: {}",
            only.unwrap_or_default(),
            Benchmark::names()
        )));
    }
    let fx = Fixtures::load()?;
    for b in chosen {
        let w = workload(b, &fx);
        time(b.as_str(), ((w.ops * scale).round() as u64).max(1), w);
    }
    Ok(())
}
