//! `mbsc bench`: times the hot paths on the Box2D demo data and prints one JSON object per
//! line, `{"name": ..., "us_per_op": ..., "ops": ...}`.

use crate::app::{self, RunSpec};
use crate::autonomy::cost::{AutonomyConfig, PlannerKind};
use crate::autonomy::lqr::lqr_gain;
use crate::autonomy::planner::{Planner, Variant};
use crate::autonomy::state_space::StateSpace;
use crate::condition::Condition;
use crate::config::SceneConfig;
use crate::input::roster::{ScriptedPilot, scripted_pilot};
use crate::learning::basis::Basis;
use crate::learning::data::{Trajectory, for_each_transition, read_trajectories};
use crate::learning::koopman::{Koopman, OnlineKoopman, fit_trajectories};
use crate::learning::model_file::LearnedModel;
use std::hint::black_box;
use std::path::PathBuf;
use std::time::Instant;

/// The demo data, `assets/data/box2d_novice_demo.csv` (see [`crate::asset_path`]).
pub fn demo_data_path() -> PathBuf {
    crate::asset_path("assets/data/box2d_novice_demo.csv")
}

fn report(name: &str, ops: u64, us_per_op: f64) {
    let line = serde_json::json!({ "name": name, "us_per_op": us_per_op, "ops": ops });
    crate::terminal::say(&format!("{line}\n"));
}

/// Batches a timing is split into; the median batch is reported, so that a moment of a busy
/// machine does not count.
const BATCHES: u64 = 9;

fn time(name: &str, ops: u64, mut f: impl FnMut(u64)) {
    // Warm up on a tenth, then time the batches.
    for i in 0..ops / 10 {
        f(i);
    }
    let per = (ops / BATCHES).max(1);
    let mut secs: Vec<f64> = (0..BATCHES)
        .map(|b| {
            let t0 = Instant::now();
            for i in b * per..(b + 1) * per {
                f(i);
            }
            t0.elapsed().as_secs_f64()
        })
        .collect();
    secs.sort_by(f64::total_cmp);
    report(name, per * BATCHES, secs[secs.len() / 2] * 1e6 / per as f64);
}

fn states(data: &[Trajectory]) -> Vec<[f64; 6]> {
    data.iter().flat_map(|t| t.x.iter().copied()).collect()
}

/// Every benchmark's name, as `--only` matches them.
pub const BENCHMARKS: [&str; 7] = [
    "sac",
    "sac-classic",
    "lqr-gain",
    "online-update",
    "fit-5000",
    "physics-tick",
    "full-tick",
];

pub fn run(only: Option<&str>, scale: f64) -> Result<(), String> {
    if !(scale.is_finite() && scale > 0.0) {
        return Err(format!("--scale must be > 0 (got {scale})"));
    }
    let want = |n: &str| only.is_none_or(|o| n.contains(o));
    if !BENCHMARKS.iter().any(|n| want(n)) {
        return Err(format!(
            "--only `{}` names no benchmark; the benchmarks are: {}",
            only.unwrap_or_default(),
            BENCHMARKS.join(", ")
        ));
    }
    let ops = |n: f64| ((n * scale).round() as u64).max(1);
    let path = demo_data_path();
    let data = read_trajectories(&path)?;
    let xs = states(&data);
    let cfg = AutonomyConfig::default();
    let nonlinear = fit_trajectories(Basis::Nonlinear, &data, 0.3);
    let linear = fit_trajectories(Basis::Linear, &data, 0.3);
    let dt = SceneConfig::default().physics.dt;

    if want("sac") {
        for (name, kind) in [
            ("sac", PlannerKind::Sac),
            ("sac-classic", PlannerKind::SacClassic),
        ] {
            if !want(name) {
                continue;
            }
            let c = AutonomyConfig {
                nonlinear_planner: kind,
                handover: false,
                ..cfg.clone()
            };
            let mut p = Planner::new(&c, Variant::Nonlinear, dt, &nonlinear, None);
            time(name, ops(200_000.0), |i| {
                black_box(p.control(black_box(&xs[i as usize % xs.len()])));
            });
        }
    }
    if want("lqr-gain") {
        let ss = StateSpace::from_koopman(&linear);
        time("lqr-gain", ops(20_000.0), |_| {
            black_box(lqr_gain(
                black_box(&ss.a),
                &ss.b0,
                &cfg.lqr_q,
                &cfg.lqr_r,
                cfg.lqr_tolerance,
                cfg.lqr_max_iterations,
            ));
        });
    }
    if want("online-update") {
        let basis = Basis::Nonlinear;
        let mut samples = Vec::new();
        for_each_transition(basis, &data, 0.3, |a, b| {
            samples.push((a.to_vec(), b.to_vec()))
        });
        let mut online = OnlineKoopman::new(Koopman::new(basis));
        let mut i = 0;
        while !online.is_recursive() && i < samples.len() {
            online.update(&samples[i].0, &samples[i].1);
            i += 1;
        }
        time("online-update", ops(500_000.0), |k| {
            let (a, b) = &samples[k as usize % samples.len()];
            online.update(black_box(a), black_box(b));
        });
    }
    if want("fit-5000") {
        let basis = Basis::Nonlinear;
        let mut samples = Vec::new();
        for_each_transition(basis, &data, 0.3, |a, b| {
            samples.push((a.to_vec(), b.to_vec()))
        });
        samples.truncate(5000);
        time("fit-5000", ops(200.0), |_| {
            let mut m = Koopman::new(basis);
            for (a, b) in &samples {
                m.accumulate(a, b);
            }
            m.fit();
            black_box(&m);
        });
    }
    for (name, condition) in [
        ("physics-tick", Condition::UserOnly),
        ("full-tick", Condition::Expert),
    ] {
        if !want(name) {
            continue;
        }
        let scene = SceneConfig::default();
        let mut spec = RunSpec::new(scene.clone(), 1, None);
        spec.condition = condition;
        spec.models.insert(
            Condition::Expert,
            LearnedModel::new(
                nonlinear.clone(),
                Some(linear.clone()),
                dt,
                vec![path.display().to_string()],
            ),
            "bench",
        );
        let mut a = app::headless_app(&spec);
        app::set_pilot(&mut a, scripted_pilot(ScriptedPilot::Expert, &scene));
        time(name, ops(50_000.0), |_| a.update());
    }
    Ok(())
}
