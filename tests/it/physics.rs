//! The Rapier world against SPEC section 1's formulas.

use crate::common::*;
use mbsc::physics::engines::EngineFiring;
use mbsc::physics::lander_body;
use mbsc::state::Scene;

#[test]
fn free_fall_matches_gravity() {
    let scene = calm_scene();
    let dt = scene.physics.dt;
    let mut app = app_with(scene, 1, 1, Box::new(Constant([0.0, 0.0])));
    tick_until_flying(&mut app);
    // Some ticks into the fall (the legs are held at their splayed limits from the start).
    for _ in 0..15 {
        app.update();
    }
    let x0 = state(&app);
    let n = 25;
    for _ in 0..n {
        app.update();
    }
    let x1 = state(&app);
    let t = n as f64 * dt;
    let g_from_v = (x1[4] - x0[4]) / t;
    assert!((g_from_v + 10.0).abs() < 0.1, "g from velocity: {g_from_v}");
    // The drop beyond what the start velocity gives: g t^2 / 2. (Rapier integrates each step in
    // `solver_iterations` substeps, so it follows the parabola more closely than Box2D's single
    // semi-implicit Euler step, whose drop would be g dt^2 n (n + 1) / 2, 4% more here.)
    let drop = x0[1] - x1[1] + x0[4] * t;
    let expected = 10.0 * t * t / 2.0;
    assert!(
        (drop / expected - 1.0).abs() < 0.01,
        "drop {drop} vs {expected}"
    );
    assert!(
        x1[3].abs() < 1e-4 && x1[5].abs() < 1e-3,
        "no sideways drift or spin: {x1:?}"
    );
}

#[test]
fn one_tick_of_full_main_thrust_gives_impulse_over_mass() {
    let scene = calm_scene();
    let (dt, g) = (scene.physics.dt, scene.world.gravity);
    let mass = lander_body::lander_mass(&scene);
    let mut app = app_with(scene, 2, 1, Box::new(Constant([0.0, 0.0])));
    tick_until_flying(&mut app);
    for _ in 0..15 {
        app.update();
    }
    let before = state(&app);
    set_command(&mut app, [1.0, 0.0]);
    app.update();
    let after = state(&app);
    let j = mbsc::lander::get::<EngineFiring>(app.world()).total_impulse();
    assert!(j[1] > 1.0, "the main engine fired: {j:?}");
    let dv = after[4] - before[4] - g * dt;
    let expected = j[1] / mass;
    assert!(
        (dv / expected - 1.0).abs() < 0.02,
        "dv {dv} vs J/m {expected}"
    );
    // The SPEC's nominal impulse: 13 * 1.0 * 4/30 (the dispersion moves it by at most 50%).
    assert!((j[1] / (13.0 * 4.0 / 30.0) - 1.0).abs() <= 0.5);
}

#[test]
fn side_engines_turn_the_lander_as_the_spec_says() {
    for (u2, sign) in [(1.0, -1.0), (-1.0, 1.0)] {
        let mut app = app_with(calm_scene(), 3, 1, Box::new(Constant([0.0, 0.0])));
        tick_until_flying(&mut app);
        let before = state(&app);
        set_command(&mut app, [0.0, u2]);
        for _ in 0..3 {
            app.update();
        }
        let after = state(&app);
        let firing = mbsc::lander::get::<EngineFiring>(app.world());
        assert_eq!(firing.side_dir, u2);
        // u2 > 0 (right engine) turns clockwise and pushes +x; u2 < 0 the opposite.
        assert!(
            sign * (after[5] - before[5]) > 0.05,
            "u2 {u2}: w {} -> {}",
            before[5],
            after[5]
        );
        assert!(
            -sign * (after[3] - before[3]) > 0.0,
            "u2 {u2}: vx {} -> {}",
            before[3],
            after[3]
        );
    }
}

#[test]
fn masses_in_rapier_are_box2d_masses() {
    use bevy::prelude::*;
    use bevy_rapier2d::prelude::ReadMassProperties;
    use mbsc::config::LegModel;
    use mbsc::physics::world::{Hull, Leg};
    for legs in [LegModel::Rigid, LegModel::Jointed] {
        let mut scene = calm_scene();
        scene.physics.legs = legs;
        let mut app = app_with(scene, 4, 1, Box::new(Constant([0.0, 0.0])));
        tick_until_flying(&mut app);
        app.update();
        let scene = app.world().resource::<Scene>().0.clone();
        let world = app.world_mut();
        let hull = *world
            .query_filtered::<&ReadMassProperties, With<Hull>>()
            .single(world)
            .unwrap()
            .get();
        let leg_bodies: Vec<f32> = world
            .query_filtered::<&ReadMassProperties, With<Leg>>()
            .iter(world)
            .map(|m| m.get().mass)
            .collect();
        let com = [
            f64::from(hull.local_center_of_mass.x),
            f64::from(hull.local_center_of_mass.y),
        ];
        let (want_mass, want_com) = match legs {
            // One body: the hull and both legs, its centre of mass below the hull's.
            LegModel::Rigid => {
                assert!(leg_bodies.is_empty(), "{legs:?}: the legs are no bodies");
                (
                    lander_body::lander_mass(&scene),
                    lander_body::lander_center_of_mass(&scene),
                )
            }
            LegModel::Jointed => {
                assert_eq!(leg_bodies.len(), 2);
                for m in leg_bodies {
                    assert!((f64::from(m) / lander_body::leg_mass(&scene) - 1.0).abs() < 1e-4);
                }
                (
                    lander_body::hull_mass(&scene),
                    lander_body::hull_centroid(&scene),
                )
            }
        };
        assert!(
            (f64::from(hull.mass) / want_mass - 1.0).abs() < 1e-4,
            "{legs:?}: body mass {} vs {want_mass}",
            hull.mass
        );
        assert!(
            (com[0] - want_com[0]).abs() < 1e-5 && (com[1] - want_com[1]).abs() < 1e-5,
            "{legs:?}: centre of mass {com:?} vs {want_com:?}"
        );
        assert_eq!(lander_body::body_center_of_mass(&scene), want_com);
    }
}

/// Descends slowly with the expert's controller and cuts the engine a few centimetres above
/// the pad.
struct SoftLanding(mbsc::input::pilot::Expert);

impl mbsc::input::pilot::Pilot for SoftLanding {
    fn name(&self) -> &str {
        "soft-landing"
    }
    fn command(&mut self, x: &[f64; 6]) -> [f64; 2] {
        if x[1] < -2.06 {
            [0.0, 0.0]
        } else {
            self.0.command(x)
        }
    }
}

#[test]
fn lander_resting_on_its_legs_neither_jitters_nor_drifts() {
    // Several seeds: the terrain beside the pad and the engine dispersion during the descent
    // differ, so the lander settles from different small motions.
    for (seed, legs) in (1..=4).flat_map(|s| {
        [
            mbsc::config::LegModel::Rigid,
            mbsc::config::LegModel::Jointed,
        ]
        .map(|l| (s, l))
    }) {
        let mut scene = calm_scene();
        scene.physics.legs = legs;
        scene.trial.leg_contact_ends_trial = false;
        scene.start.position = (10.0, 5.0);
        let mut expert = mbsc::input::pilot::Expert::with_target(&scene, "soft", [0.0, -4.0]);
        expert.gains.vy_down = 0.3;
        let mut app = app_with(scene, seed, 1, Box::new(SoftLanding(expert)));
        tick_until_flying(&mut app);
        for _ in 0..1500 {
            app.update();
        }
        let rest = state(&app);
        let (mut max_v, mut max_w, mut max_dp, mut max_da) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        for _ in 0..500 {
            app.update();
            let x = state(&app);
            max_v = max_v.max(x[3].hypot(x[4]));
            max_w = max_w.max(x[5].abs());
            max_dp = max_dp.max((x[0] - rest[0]).hypot(x[1] - rest[1]));
            max_da = max_da.max((x[2] - rest[2]).abs());
        }
        let trial = mbsc::lander::get::<mbsc::state::TrialState>(app.world());
        assert_eq!(
            trial.trials_done, 0,
            "seed {seed}: the trial is still running: {:?}",
            trial.last_outcome
        );
        assert!(
            mbsc::lander::get::<mbsc::state::Observation>(app.world())
                .contacts
                .leg,
            "seed {seed}: on its legs"
        );
        assert!(rest[1] > -6.0 + 3.3, "seed {seed}: above the pad: {rest:?}");
        // Still to a fraction of a millimetre and a milliradian over ten seconds.
        assert!(
            max_dp < 1e-3 && max_da < 1e-3,
            "seed {seed}, {legs:?}: drift {max_dp} m, turn {max_da} rad"
        );
        assert!(
            max_v < 2e-3 && max_w < 5e-3,
            "seed {seed}, {legs:?}: jitter v {max_v} m/s, w {max_w} rad/s"
        );
    }
}

#[test]
fn rigid_and_jointed_legs_fly_the_same_trial() {
    // In flight the motor holds each leg at its limit, so the legs move with the hull: both leg
    // models fly the expert's trial to the same outcome, on paths a few centimetres apart (the
    // joint's servo is not perfectly stiff, and the expert's feedback carries the difference).
    use mbsc::config::LegModel;
    use mbsc::state::TrialState;
    for seed in [1, 2, 3] {
        let mut apps: Vec<_> = [LegModel::Rigid, LegModel::Jointed]
            .into_iter()
            .map(|legs| {
                let mut scene = mbsc::config::SceneConfig::default();
                scene.physics.legs = legs;
                app_with_pilot(scene, seed, 1, ScriptedPilot::Expert)
            })
            .collect();
        let (mut worst_p, mut ticks) = (0.0f64, 0);
        let done = |a: &bevy::app::App| mbsc::lander::get::<TrialState>(a.world()).trials_done > 0;
        while !(done(&apps[0]) && done(&apps[1])) && ticks < 2000 {
            for a in &mut apps {
                if !done(a) {
                    a.update();
                }
            }
            let (r, j) = (state(&apps[0]), state(&apps[1]));
            worst_p = worst_p.max((r[0] - j[0]).hypot(r[1] - j[1]));
            ticks += 1;
        }
        let outcome = |a: &bevy::app::App| mbsc::lander::get::<TrialState>(a.world()).last_outcome;
        assert!(outcome(&apps[0]).is_some(), "seed {seed}: the trial ended");
        assert_eq!(outcome(&apps[0]), outcome(&apps[1]), "seed {seed}");
        assert!(
            worst_p < 0.25,
            "seed {seed}: the paths are {worst_p} m apart"
        );
    }
}
