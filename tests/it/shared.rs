//! Shared control in the headless app: conditions switch on the next tick, MDA only ever lets
//! the human's input through or blocks it, and Online learns only from admitted ticks.

use crate::common::*;
use bevy::prelude::*;
use mbsc::app::{self, RunSpec};
use mbsc::bookkeeping::writer::RunWriter;
use mbsc::condition::ConditionStatus;
use mbsc::condition::library::ModelLibrary;
use mbsc::condition::online::OnlineLearner;
use mbsc::config::AllocationRule;
use mbsc::config::Condition;
use mbsc::config::SceneConfig;
use mbsc::config::Variant;
use mbsc::config::online::{GateTick, OnlineConfig, SampleInput};
use mbsc::input::roster::scripted_pilot;
use mbsc::state::ActiveCondition;
use mbsc::state::ActiveVariant;
use mbsc::state::AppliedCommand;
use mbsc::state::AutonomyCommand;
use mbsc::state::Scene;
use mbsc::state::{TrialPhase, TrialState};

fn library(scene: &SceneConfig) -> ModelLibrary {
    let mut lib = ModelLibrary::default();
    let scene = Scene(scene.clone());
    for (c, f) in [
        (Condition::Expert, "expert.ron"),
        (Condition::General, "general.ron"),
        (Condition::Individual, "general.ron"),
    ] {
        lib.load(
            c,
            &std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("assets/models")
                .join(f),
            &scene,
        )
        .unwrap();
    }
    lib
}

fn shared_app(
    scene: SceneConfig,
    condition: Condition,
    variant: Variant,
    pilot: ScriptedPilot,
    trials: u32,
) -> App {
    let mut spec = RunSpec::new(scene.clone(), 7, Some(trials));
    spec.condition = condition;
    spec.variant = variant;
    spec.models = library(&scene);
    let mut a = app::headless_app(&spec);
    app::set_pilot(&mut a, scripted_pilot(pilot, &scene));
    a
}

#[test]
fn switching_condition_takes_effect_on_the_next_tick() {
    let mut a = shared_app(
        SceneConfig::default(),
        Condition::UserOnly,
        Variant::Nonlinear,
        ScriptedPilot::Expert,
        3,
    );
    tick_until_flying(&mut a);
    for _ in 0..5 {
        a.update();
        assert_eq!(
            mbsc::lander::get::<AutonomyCommand>(a.world()).0,
            None,
            "no autonomy under User Only"
        );
    }
    for (c, v) in [
        (Condition::Expert, Variant::Nonlinear),
        (Condition::General, Variant::Linear),
        (Condition::Online, Variant::Nonlinear),
        (Condition::UserOnly, Variant::Nonlinear),
    ] {
        mbsc::lander::get_mut::<ActiveCondition>(a.world_mut()).0 = c;
        mbsc::lander::get_mut::<ActiveVariant>(a.world_mut()).0 = v;
        a.update();
        let ua = mbsc::lander::get::<AutonomyCommand>(a.world()).0;
        assert_eq!(
            ua.is_some(),
            c != Condition::UserOnly,
            "{c} {v}: autonomy {ua:?} on the first tick after the switch"
        );
        assert_eq!(
            mbsc::lander::get::<ConditionStatus>(a.world())
                .installed
                .map(|i| i.0),
            Some(c)
        );
        let rows = &mbsc::lander::get::<mbsc::bookkeeping::trial::RunLog>(a.world()).rows;
        assert_eq!(
            rows.last().unwrap().condition,
            c,
            "the logged tick carries the new condition"
        );
    }
}

#[test]
fn a_condition_without_its_model_runs_no_autonomy_and_says_why() {
    let mut spec = RunSpec::new(SceneConfig::default(), 1, Some(1));
    spec.condition = Condition::Individual;
    let mut a = app::headless_app(&spec);
    app::set_pilot(
        &mut a,
        scripted_pilot(ScriptedPilot::Expert, &SceneConfig::default()),
    );
    tick_until_flying(&mut a);
    a.update();
    assert_eq!(mbsc::lander::get::<AutonomyCommand>(a.world()).0, None);
    let status = mbsc::lander::get::<ConditionStatus>(a.world());
    assert!(
        status
            .error
            .as_deref()
            .unwrap_or("")
            .contains("Individual Koopman needs a model"),
        "{status:?}"
    );
}

/// One logged tick: (u_h, u_a, applied, admitted).
type LoggedTick = ([f64; 2], Option<[f64; 2]>, [f64; 2], [bool; 2]);

/// Reads a run's steps.csv, a [`LoggedTick`] per row.
fn logged(dir: &std::path::Path) -> Vec<LoggedTick> {
    let mut r = csv::Reader::from_path(dir.join("steps.csv")).unwrap();
    let h = r.headers().unwrap().clone();
    let col = |n: &str| h.iter().position(|c| c == n).unwrap();
    let (u1, u2, a1, a2, p1, p2, m1, m2) = (
        col("u1"),
        col("u2"),
        col("ua1"),
        col("ua2"),
        col("applied1"),
        col("applied2"),
        col("admitted1"),
        col("admitted2"),
    );
    r.records()
        .map(|rec| {
            let rec = rec.unwrap();
            let f = |i: usize| rec[i].parse::<f64>().unwrap();
            let ua = if rec[a1].is_empty() {
                None
            } else {
                Some([f(a1), f(a2)])
            };
            (
                [f(u1), f(u2)],
                ua,
                [f(p1), f(p2)],
                [&rec[m1] == "1", &rec[m2] == "1"],
            )
        })
        .collect()
}

#[test]
fn the_applied_control_is_the_humans_input_or_zero_as_the_rule_says() {
    for rule in [AllocationRule::InnerProduct, AllocationRule::PerAxis] {
        for condition in [Condition::Expert, Condition::General, Condition::Online] {
            let mut scene = SceneConfig::default();
            scene.allocation.rule = rule;
            let tmp = tempfile::tempdir().unwrap();
            let dir = tmp.path().join("run");
            let mut a = shared_app(
                scene,
                condition,
                Variant::Nonlinear,
                ScriptedPilot::Noisy,
                3,
            );
            app::set_writer(&mut a, RunWriter::create(&dir).unwrap());
            app::run_to_end(&mut a, 100_000).unwrap();
            let rows = logged(&dir);
            assert!(rows.len() > 50);
            let mut blocked = 0;
            for (h, ua, u, adm) in rows {
                let ua = ua.expect("every shared-control tick logs the autonomy's control");
                for i in 0..2 {
                    // The log holds f32: compare at that precision.
                    let same = (u[i] - h[i]).abs() <= 1e-6 * (1.0 + h[i].abs());
                    assert!(
                        if adm[i] { same } else { u[i] == 0.0 },
                        "{rule:?} {condition}: axis {i}: human {h:?} autonomy {ua:?} applied {u:?} admitted {adm:?}"
                    );
                }
                let expect = match rule {
                    AllocationRule::InnerProduct => {
                        let ok = h[0] * ua[0] + h[1] * ua[1] >= 0.0;
                        [ok, ok]
                    }
                    AllocationRule::PerAxis => [0, 1]
                        .map(|i| (h[i] > 0.0) == (ua[i] > 0.0) && (h[i] < 0.0) == (ua[i] < 0.0)),
                    other => unreachable!("{other:?} is not one of MDA's rules"),
                };
                // f32 rounding can flip a product that is 0 to within a hair; skip those.
                let marginal = (h[0] * ua[0] + h[1] * ua[1]).abs() < 1e-5;
                if !marginal || rule == AllocationRule::PerAxis {
                    assert_eq!(adm, expect, "{rule:?}: human {h:?} autonomy {ua:?}");
                }
                blocked += usize::from(!adm[0] || !adm[1]);
            }
            assert!(
                blocked > 0,
                "{rule:?} {condition}: the noisy pilot is blocked sometimes"
            );
        }
    }
}

/// Flies Online under the scene's `online` choices and checks, tick by tick, that a sample is
/// learned exactly when they say; returns (learned, skipped for want of an admitted tick).
fn online_learns_as_the_scene_says(online: OnlineConfig) -> (u32, u32) {
    let scene = SceneConfig {
        online: online.clone(),
        ..SceneConfig::default()
    };
    let mut a = shared_app(
        scene,
        Condition::Online,
        Variant::Nonlinear,
        ScriptedPilot::Noisy,
        10,
    );
    let every_tick = online.sample_input == SampleInput::AppliedEveryTick;
    let (mut learned, mut skipped) = (0, 0);
    // (trial, admitted, state, after a reset jump, MDA cut main / side) of the previous
    // flying tick.
    type Prev = (u32, bool, [f64; 6], bool, [bool; 2]);
    let mut prev: Option<Prev> = None;
    // This trial's samples and cut ones as counted here: `trials.csv`'s `online_*` columns.
    let mut counted = mbsc::state::OnlineSamples::default();
    for _ in 0..6000 {
        let t = mbsc::lander::get::<TrialState>(a.world());
        let (trial, flying_tick) = (t.index, t.phase == TrialPhase::Flying);
        if t.phase == TrialPhase::Done {
            break;
        }
        let before = mbsc::lander::try_get::<OnlineLearner>(a.world())
            .map(|l| (l.updates, l.learner.model.k.clone()));
        a.update();
        let (Some((n0, k0)), true, Some(l)) = (
            before,
            flying_tick,
            mbsc::lander::try_get::<OnlineLearner>(a.world()),
        ) else {
            prev = None;
            continue;
        };
        let changed = l.updates != n0;
        assert_eq!(
            changed,
            l.learner.model.k != k0,
            "K changes exactly when a sample is learned"
        );
        let x = mbsc::lander::get::<mbsc::state::Observation>(a.world()).prev;
        let adm = mbsc::lander::get::<AppliedCommand>(a.world()).admitted;
        let applied = mbsc::lander::get::<AppliedCommand>(a.world()).u;
        let human = mbsc::lander::get::<mbsc::state::PilotCommand>(a.world()).u;
        // A thrust cut: the engine the raw input fires is not the one the applied control
        // fires (the main engine fires above 0, the side engines past 0.5).
        let fires = |u: [f64; 2]| {
            (
                u[0] > 0.0,
                if u[1].abs() > 0.5 { u[1].signum() } else { 0.0 },
            )
        };
        let (r, p) = (fires(human), fires(applied));
        let cut = [
            r.0 != p.0 || (r.0 && human[0] != applied[0]),
            r.1 != p.1 || (r.1 != 0.0 && human[1] != applied[1]),
        ];
        // Any axis admitted (the authors' code), or every tick.
        let admitted = every_tick || adm[0] || adm[1];
        let mut after_reset = false;
        if let Some((pt, padm, px, p_after, pcut)) = prev {
            let jump = (x[0] - px[0]).abs() + (x[1] - px[1]).abs() >= 0.3;
            let gate = match online.gate {
                GateTick::Made => padm,
                GateTick::Next => admitted,
            };
            let should = gate && pt == trial && !jump && !p_after;
            after_reset = jump && online.reset_skips_next;
            assert_eq!(
                changed, should,
                "{online:?}: learned {changed}, previous tick admitted {padm}, this one {admitted}"
            );
            if should {
                learned += 1;
                counted = counted.of(trial);
                counted.learned += 1;
                for (n, c) in counted.cut.iter_mut().zip(pcut) {
                    *n += u32::from(c);
                }
            } else if !gate {
                skipped += 1;
            }
        } else {
            assert!(!changed, "nothing to learn on a trial's first tick");
        }
        prev = Some((trial, admitted, x, after_reset, cut));
        assert_eq!(
            mbsc::lander::get::<mbsc::state::OnlineSamples>(a.world()).of(trial),
            counted.of(trial),
            "{online:?}: the trial's counts for trials.csv"
        );
    }
    (learned, skipped)
}

#[test]
fn online_learns_only_from_admitted_ticks() {
    let (learned, skipped) = online_learns_as_the_scene_says(OnlineConfig::default());
    assert!(
        learned > 50 && skipped > 10,
        "learned {learned}, skipped {skipped}"
    );
}

#[test]
fn online_learner_choices_gate_as_named() {
    let (raw, _) = online_learns_as_the_scene_says(OnlineConfig::default());
    for online in [
        OnlineConfig {
            gate: GateTick::Next,
            ..OnlineConfig::default()
        },
        OnlineConfig {
            reset_skips_next: true,
            ..OnlineConfig::default()
        },
        OnlineConfig {
            sample_input: SampleInput::Applied,
            ..OnlineConfig::default()
        },
    ] {
        let (learned, _) = online_learns_as_the_scene_says(online.clone());
        assert!(learned > 50, "{online:?}: learned {learned}");
    }
    let every = OnlineConfig {
        sample_input: SampleInput::AppliedEveryTick,
        ..OnlineConfig::default()
    };
    let (all, skipped) = online_learns_as_the_scene_says(every);
    assert_eq!(skipped, 0, "every flying tick is learned");
    assert!(
        all > raw,
        "every tick {all} against the admitted ones {raw}"
    );
}

#[test]
fn the_autonomy_alone_lands_on_each_shipped_model() {
    // A model worth shipping: its planner, flying by itself, lands (the scripted expert's own
    // 10 trials gave one on which SAC landed 36 of 100).
    for c in ["expert", "general"] {
        for v in ["nonlinear", "linear"] {
            let (ok, n) = simulate_successes(&[
                "--pilot",
                "autonomy",
                "--condition",
                c,
                "--variant",
                v,
                "--trials",
                "20",
                "--seed",
                "3",
            ]);
            // The General model is fitted on three simulated novices' bang-bang data; its
            // linear model's LQR is the weakest alone (84 of 100 with seed 3).
            let least = if (c, v) == ("general", "linear") {
                14
            } else {
                18
            };
            assert!(
                ok >= least,
                "{c} {v}: the autonomy alone landed {ok} of {n}"
            );
        }
    }
}

#[test]
fn by_default_expert_koopman_helps_the_impaired_pilots() {
    // SPEC 7's default, the per-axis rule of the authors' code, with no `--rule` flag. Under the
    // paper's printed inner-product rule the same pilots are not helped: see the README
    // ("Shared control with simulated pilots").
    for pilot in ["noisy", "laggy"] {
        let run = |condition: &str| {
            simulate_successes(&[
                "--pilot",
                pilot,
                "--condition",
                condition,
                "--trials",
                "30",
                "--seed",
                "3",
            ])
        };
        let (alone, n) = run("user-only");
        let (shared, _) = run("expert");
        assert!(
            2 * alone <= n,
            "{pilot} alone lands {alone} of {n}: not impaired"
        );
        assert!(
            2 * shared >= 3 * alone && shared > alone,
            "{pilot}: {shared} with Expert Koopman vs {alone} alone, of {n}"
        );
    }
}

/// Arbitration in the tick: the applied control is always one of its candidates (the grid, the
/// human's, the autonomy's), it overrides the noisy pilot on some ticks, and with a margin of 1
/// it passes the human's control on every tick.
#[test]
fn arbitration_applies_one_of_its_candidates() {
    let grid = [-1.0, -0.5, 0.0, 0.5, 1.0];
    let near = |a: f64, b: f64| (a - b).abs() <= 1e-6 * (1.0 + b.abs());
    for margin in [0.2, 1.0] {
        let mut scene = SceneConfig::default();
        scene.allocation.rule = AllocationRule::Arbitration;
        scene.allocation.arbitration_margin = margin;
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("run");
        let mut a = shared_app(
            scene,
            Condition::Expert,
            Variant::Nonlinear,
            ScriptedPilot::Noisy,
            3,
        );
        app::set_writer(&mut a, RunWriter::create(&dir).unwrap());
        app::run_to_end(&mut a, 100_000).unwrap();
        let rows = logged(&dir);
        assert!(rows.len() > 50);
        let mut overridden = 0;
        for (h, ua, u, _) in rows {
            let ua = ua.expect("the autonomy's control is logged");
            let is = |c: [f64; 2]| near(u[0], c[0]) && near(u[1], c[1]);
            let on_grid =
                grid.iter().any(|&g| near(u[0], g)) && grid.iter().any(|&g| near(u[1], g));
            assert!(
                is(h) || is(ua) || on_grid,
                "margin {margin}: applied {u:?} is no candidate (human {h:?}, autonomy {ua:?})"
            );
            overridden += usize::from(!is(h));
        }
        if margin == 1.0 {
            assert_eq!(overridden, 0, "a margin of 1 passes the human's control");
        } else {
            assert!(overridden > 0, "arbitration never overrode the noisy pilot");
        }
    }
}
