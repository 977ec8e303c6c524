//! Helpers shared by the integration tests.

use bevy::prelude::*;
use mbsc::app::{self, RunSpec};
use mbsc::config::{SceneConfig, StartNoise};
use mbsc::input::pilot::Pilot;
pub use mbsc::input::roster::ScriptedPilot;
use mbsc::input::roster::scripted_pilot;
use mbsc::state::Observation;
use mbsc::state::{TrialPhase, TrialState};

/// The study's scene with a shorter protocol: the same phases, half a minute of training and
/// `data` data-collection trials, `per_condition` trials per block and `online` Online trials.
pub fn short_protocol(data: u32, per_condition: u32, online: u32) -> SceneConfig {
    let mut s = SceneConfig::default();
    s.protocol.training_minutes = 0.5;
    s.protocol.data_collection_trials = data;
    s.protocol.trials_per_condition = per_condition;
    s.protocol.online_trials = online;
    s
}

/// The shortest protocol the tests fly: three data-collection trials, one trial per block,
/// two Online.
pub fn one_per_block() -> SceneConfig {
    short_protocol(3, 1, 2)
}

/// The study's scene with a calm start: no position noise, no start angle, no start force.
pub fn calm_scene() -> SceneConfig {
    let mut s = SceneConfig::default();
    s.start.noise = StartNoise::Gaussian(0.0);
    s.start.angle_half_range = 0.0;
    s.start.force_half_range = 0.0;
    s
}

/// A headless app flying `pilot` for `trials` trials.
pub fn app_with(scene: SceneConfig, seed: u64, trials: u32, pilot: Box<dyn Pilot>) -> App {
    let mut app = app::headless_app(&RunSpec::new(scene, seed, Some(trials)));
    app::set_pilot(&mut app, pilot);
    app
}

pub fn app_with_pilot(scene: SceneConfig, seed: u64, trials: u32, pilot: ScriptedPilot) -> App {
    let p = scripted_pilot(pilot, &scene);
    app_with(scene, seed, trials, p)
}

/// Tick until the first trial is flying (spawn, then the start push): the state after it is
/// the first recorded one.
pub fn tick_until_flying(app: &mut App) {
    for _ in 0..10 {
        if mbsc::lander::get::<TrialState>(app.world()).phase == TrialPhase::Flying {
            return;
        }
        app.update();
    }
    panic!("the trial never started");
}

pub fn state(app: &App) -> [f64; 6] {
    mbsc::lander::get::<Observation>(app.world()).x
}

/// A pilot that replays a fixed command.
pub struct Constant(pub [f64; 2]);

impl Pilot for Constant {
    fn name(&self) -> &str {
        "constant"
    }
    fn command(&mut self, _x: &[f64; 6]) -> [f64; 2] {
        self.0
    }
}

/// Set the command of a [`Constant`] pilot in a running app.
pub fn set_command(app: &mut App, u: [f64; 2]) {
    app::set_pilot(app, Box::new(Constant(u)));
}

/// Runs the `mbsc` binary: (exit code, stdout, stderr).
pub fn mbsc(args: &[&str]) -> (i32, String, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_mbsc"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into(),
        String::from_utf8_lossy(&out.stderr).into(),
    )
}

/// Runs `mbsc report --in INPUT --out OUT MORE...`: exit code, stdout, stderr.
pub fn report(
    input: &std::path::Path,
    out: &std::path::Path,
    more: &[&str],
) -> (i32, String, String) {
    let mut args = vec![
        "report",
        "--in",
        input.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(more);
    mbsc(&args)
}

/// Runs `mbsc simulate --out OUT ARGS...` and asserts that it succeeded; its standard output.
pub fn simulate_ok(out: &std::path::Path, args: &[&str]) -> String {
    let mut all = vec!["simulate", "--out", out.to_str().unwrap()];
    all.extend_from_slice(args);
    let (code, stdout, err) = mbsc(&all);
    assert_eq!(code, 0, "mbsc simulate {args:?}: {err}");
    stdout
}

/// Runs `mbsc simulate` with `args` (and an `--out` of its own) and counts the successful
/// trials in its `trials.csv`: (successes, trials).
pub fn simulate_successes(args: &[&str]) -> (usize, usize) {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("run");
    simulate_ok(&out, args);
    let trials = std::fs::read_to_string(out.join("trials.csv")).unwrap();
    let outcomes: Vec<_> = trials
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(4).unwrap().to_string())
        .collect();
    (
        outcomes.iter().filter(|o| *o == "success").count(),
        outcomes.len(),
    )
}

/// Sends a "test pad connected" event for `pad` and runs one update.
pub fn connect_pad(app: &mut App, pad: Entity) {
    use bevy::input::gamepad::{GamepadConnection, GamepadConnectionEvent};
    let c = GamepadConnection::Connected {
        name: "Test pad".into(),
        vendor_id: None,
        product_id: None,
    };
    app.world_mut()
        .write_message(GamepadConnectionEvent::new(pad, c));
    app.update();
}

/// Every file under `root`, by relative path, with its bytes.
pub fn tree(root: &std::path::Path) -> std::collections::BTreeMap<String, Vec<u8>> {
    let mut out = std::collections::BTreeMap::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let rel = p.strip_prefix(root).unwrap().display().to_string();
                out.insert(rel, std::fs::read(&p).unwrap());
            }
        }
    }
    out
}
