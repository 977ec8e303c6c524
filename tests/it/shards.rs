//! Shards of one run started at the same instant into a new folder, as a Slurm job array starts
//! its tasks: they agree on the folder's parameters and together write what one process
//! writes; a shard that dies is reported by the others' `--wait` in time, and `--resume`
//! finishes the run.

use crate::common::tree;
use std::path::Path;
use std::process::{Child, Command, Stdio};

/// The arguments of one small run of each command into `out`.
fn args(command: &str, out: &Path) -> Vec<String> {
    let fixed: &[&str] = match command {
        "study" => &["study", "--participants", "4", "--seed", "3"],
        "power" => &[
            "power",
            "--participants",
            "2,3",
            "--replicates",
            "4",
            "--seed",
            "3",
        ],
        "calibrate" => &[
            "calibrate",
            "--participants",
            "4",
            "--replicates",
            "1",
            "--generations",
            "1",
            "--candidates",
            "4",
            "--seed",
            "3",
        ],
        other => panic!("no such command {other}"),
    };
    let mut a: Vec<String> = fixed.iter().map(|s| s.to_string()).collect();
    a.extend(["--threads".into(), "1".into(), "--out".into()]);
    a.push(out.display().to_string());
    a
}

fn start(args: &[String]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_mbsc"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("mbsc starts")
}

fn finish(child: Child) -> (i32, String) {
    let out = child.wait_with_output().expect("mbsc ends");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr),
    )
}

#[test]
fn shards_started_together_write_what_one_process_writes() {
    let tmp = tempfile::tempdir().unwrap();
    for command in ["study", "power", "calibrate"] {
        let whole = tmp.path().join(format!("{command}-whole"));
        let (code, text) = finish(start(&args(command, &whole)));
        assert_eq!(code, 0, "{command}: {text}");
        let one = tree(&whole);
        for m in [2, 4] {
            let out = tmp.path().join(format!("{command}-{m}"));
            // Every shard is started before any is waited for.
            let children: Vec<Child> = (0..m)
                .map(|i| {
                    let mut a = args(command, &out);
                    a.extend(["--shard".into(), format!("{i}/{m}")]);
                    if command == "calibrate" {
                        a.push("--wait".into());
                    }
                    start(&a)
                })
                .collect();
            for (i, c) in children.into_iter().enumerate() {
                let (code, text) = finish(c);
                assert_eq!(code, 0, "{command} shard {i}/{m}: {text}");
            }
            let got = tree(&out);
            let names = |t: &std::collections::BTreeMap<String, Vec<u8>>| {
                t.keys().cloned().collect::<Vec<_>>()
            };
            assert_eq!(
                names(&got),
                names(&one),
                "{command} in {m} shards: other files"
            );
            for (name, bytes) in &one {
                assert!(
                    got[name] == *bytes,
                    "{command} in {m} shards: {name} differs"
                );
            }
        }
    }
}

#[test]
fn a_dead_shard_is_reported_by_the_others_wait_and_resume_finishes_the_run() {
    let tmp = tempfile::tempdir().unwrap();
    let whole = tmp.path().join("whole");
    let (code, text) = finish(start(&args("calibrate", &whole)));
    assert_eq!(code, 0, "{text}");
    let out = tmp.path().join("sharded");
    let shard = |i: usize| {
        let mut a = args("calibrate", &out);
        a.extend(
            [
                "--shard",
                &format!("{i}/2"),
                "--wait",
                "--wait-timeout",
                "2",
            ]
            .map(String::from),
        );
        a
    };
    let waiting = start(&shard(0));
    let mut dead = start(&shard(1));
    // Shard 1 dies once the run is claimed, before it has flown a candidate.
    while !out.join("calibrate.ron").exists() {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    std::thread::sleep(std::time::Duration::from_millis(200));
    dead.kill().unwrap();
    let _ = dead.wait();
    let (code, text) = finish(waiting);
    assert_eq!(code, 2, "{text}");
    assert!(
        text.contains("waiting for generation 0's candidate(s) 1, 3 of shard 1/2"),
        "it says what it waits for: {text}"
    );
    assert!(
        text.contains("gave up waiting after 2 s") && text.contains("--resume and no --shard"),
        "it gives up naming the missing work and how to finish it: {text}"
    );
    // One process with --resume flies what is missing: the files of an uninterrupted run.
    let mut a = args("calibrate", &out);
    a.push("--resume".into());
    let (code, text) = finish(start(&a));
    assert_eq!(code, 0, "{text}");
    assert!(
        tree(&out) == tree(&whole),
        "the resumed run differs from one run"
    );
}
