//! The command line refuses bad input with a message and a non-zero exit, and never
//! overwrites a run.

use std::process::Command;

fn mbsc(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_mbsc")).args(args).output().unwrap();
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stdout).into(), String::from_utf8_lossy(&out.stderr).into())
}

#[test]
fn scene_with_a_wrong_field_is_refused_by_name() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = tmp.path().join("bad.ron");
    std::fs::write(&scene, "(engines: (main_powr: 13.0))").unwrap();
    let out = tmp.path().join("run");
    let (code, _, err) = mbsc(&["simulate", "--pilot", "expert", "--trials", "1", "--out", out.to_str().unwrap(), "--scene", scene.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(err.contains("main_powr"), "{err}");
    assert!(!out.exists(), "nothing written for a refused scene");
}

#[test]
fn scene_with_a_value_out_of_range_is_refused_by_name() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = tmp.path().join("bad.ron");
    std::fs::write(&scene, "(success: (max_distance: -1.0))").unwrap();
    let (code, _, err) = mbsc(&["simulate", "--pilot", "expert", "--out", tmp.path().join("r").to_str().unwrap(), "--scene", scene.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(err.contains("success.max_distance"), "{err}");
}

#[test]
fn shipped_scenes_load() {
    for f in ["scenes/study.ron", "scenes/realtime.ron"] {
        let cfg = mbsc::config::SceneConfig::load(std::path::Path::new(f)).unwrap();
        let ticks = if f.contains("realtime") { 50.0 } else { 10.0 };
        assert_eq!(cfg.timing.ticks_per_second, ticks);
        assert_eq!(cfg.engines, mbsc::config::EngineConfig::default(), "{f} holds the study's engines");
    }
}

#[test]
fn existing_output_folder_is_never_overwritten() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("run");
    let (code, stdout, _) = mbsc(&["simulate", "--pilot", "expert", "--trials", "2", "--seed", "4", "--out", out.to_str().unwrap()]);
    assert_eq!(code, 0);
    assert!(stdout.contains("2 trials"), "{stdout}");
    let before = std::fs::read(out.join("steps.csv")).unwrap();
    let (code, _, err) = mbsc(&["simulate", "--pilot", "idle", "--trials", "1", "--out", out.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(err.contains("already exists"), "{err}");
    assert_eq!(std::fs::read(out.join("steps.csv")).unwrap(), before);
}

#[test]
fn unknown_pilot_is_refused() {
    let (code, _, err) = mbsc(&["simulate", "--pilot", "ace", "--out", "/nonexistent/x"]);
    assert_ne!(code, 0);
    assert!(err.contains("expert"), "{err}");
}
