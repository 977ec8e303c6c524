//! `mbsc compare`: every rule on the same pilots and trials; shards and resumes give one run's
//! files.

use crate::common::{mbsc, tree};
use std::path::Path;

/// A short protocol: no training, 3 data trials.
const SHORT: &str = "(protocol: (training_minutes: 0.0, data_collection_trials: 3))";

fn rows(path: &Path) -> Vec<csv::StringRecord> {
    csv::Reader::from_path(path)
        .unwrap()
        .records()
        .map(Result::unwrap)
        .collect()
}

#[test]
fn every_rule_flies_the_same_trials_and_shards_give_one_run() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = tmp.path().join("short.ron");
    std::fs::write(&scene, SHORT).unwrap();
    // The comparison every step here runs, into `out`, with `more` arguments.
    let compare = |out: &Path, more: &[&str]| {
        let mut args = vec![
            "compare",
            "--rules",
            "per-axis,blend,human-only",
            "--participants",
            "3",
            "--trials",
            "2",
            "--peers",
            "noisy",
            "--seed",
            "5",
            "--threads",
            "2",
            "--scene",
            scene.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(more);
        mbsc(&args)
    };
    let run = |out: &Path, more: &[&str]| {
        let (code, stdout, err) = compare(out, more);
        assert_eq!(code, 0, "{err}");
        stdout
    };
    let whole = tmp.path().join("whole");
    let said = run(&whole, &[]);
    assert!(said.contains("compare.md"), "{said}");
    // The same trial seeds under every rule, for a participant and for the peer.
    for unit in ["participant-01", "peer-noisy"] {
        let seeds: Vec<Vec<String>> = ["per-axis", "blend", "human-only"]
            .iter()
            .map(|r| {
                rows(&whole.join(unit).join(r).join("trials.csv"))
                    .iter()
                    .map(|t| t[6].to_string())
                    .collect()
            })
            .collect();
        assert_eq!(seeds[0].len(), 2);
        assert!(seeds.iter().all(|s| *s == seeds[0]), "{unit}: {seeds:?}");
    }
    // Each rule's applied control is its formula of the logged human and autonomy controls.
    let steps = |r: &str| rows(&whole.join("participant-00").join(r).join("steps.csv"));
    let f = |row: &csv::StringRecord, i: usize| row[i].parse::<f64>().unwrap();
    for row in steps("human-only") {
        assert_eq!((f(&row, 12), f(&row, 13)), (f(&row, 8), f(&row, 9)));
    }
    let blend = steps("blend");
    assert!(blend.len() > 20);
    for row in &blend {
        for (u, ua, applied) in [(8, 10, 12), (9, 11, 13)] {
            let want = 0.5 * f(row, u) + 0.5 * f(row, ua);
            assert!((f(row, applied) - want).abs() < 1e-6, "{row:?}");
        }
    }
    let md = std::fs::read_to_string(whole.join("compare.md")).unwrap();
    assert!(md.contains("| participants (3) | blend |"), "{md}");
    assert!(md.contains("| noisy (1) | human-only |"), "{md}");
    assert!(whole.join("compare.json").exists() && whole.join("success-vs-share.png").exists());
    // Two shards into one folder: the first waits for the second's pilots, the second writes
    // the report; every file as one run wrote it.
    let sharded = tmp.path().join("sharded");
    let first = run(&sharded, &["--shard", "0/2"]);
    assert!(first.contains("waits for"), "{first}");
    run(&sharded, &["--shard", "1/2"]);
    run(&sharded, &["--resume"]);
    assert!(
        tree(&whole) == tree(&sharded),
        "the shards differ from one run"
    );
    // A half-written pilot is redone by --resume, to the same files.
    std::fs::remove_file(sharded.join("participant-02/blend/trials.csv")).unwrap();
    let (code, _, err) = compare(&sharded, &[]);
    assert_eq!(
        code, 2,
        "an existing pilot folder is refused without --resume"
    );
    assert!(err.contains("never overwritten"), "{err}");
    run(&sharded, &["--resume"]);
    assert!(
        tree(&whole) == tree(&sharded),
        "the resume differs from one run"
    );
}

#[test]
fn a_comparison_refuses_what_it_cannot_fly() {
    for (args, says) in [
        (&["--condition", "user-only"][..], "no autonomy"),
        (&["--rules", "blend,blend"][..], "twice"),
        (&["--peers", "nobody"][..], "--peers"),
        (&["--participants", "1"][..], "at least 2"),
        (&["--rule", "blend"][..], "--rules"),
    ] {
        let mut a = vec!["compare"];
        a.extend_from_slice(args);
        let (code, _, err) = mbsc(&a);
        assert_eq!(code, 2, "{args:?}");
        assert!(err.contains(says), "{args:?}: {err}");
    }
}
