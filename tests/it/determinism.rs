//! The same seed gives byte-identical logs; another seed does not.

use crate::common::*;
use mbsc::app;
use mbsc::bookkeeping::log::RunWriter;
use mbsc::learning::data::TRAJECTORY_COLUMNS;

fn run(seed: u64, dir: &std::path::Path) -> (Vec<u8>, Vec<u8>) {
    let mut app = app_with_pilot(mbsc::config::SceneConfig::default(), seed, 5, "expert");
    app::set_writer(&mut app, RunWriter::create(dir).unwrap());
    app::run_to_end(&mut app, 100_000).unwrap();
    drop(app);
    (
        std::fs::read(dir.join("steps.csv")).unwrap(),
        std::fs::read(dir.join("trials.csv")).unwrap(),
    )
}

#[test]
fn same_seed_same_bytes() {
    let tmp = tempfile::tempdir().unwrap();
    let a = run(7, &tmp.path().join("a"));
    let b = run(7, &tmp.path().join("b"));
    let c = run(8, &tmp.path().join("c"));
    assert_eq!(a, b);
    assert_ne!(a.0, c.0);
    let text = String::from_utf8(a.0).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    assert_eq!(&header[..10], &TRAJECTORY_COLUMNS[..]);
    let trials = String::from_utf8(a.1).unwrap();
    assert_eq!(trials.lines().count(), 6, "header and five trials");
    // Every trial's rows are on disk, numbered from 0.
    let rows = text.lines().skip(1).filter(|l| l.starts_with("4,")).count();
    let header: Vec<&str> = trials.lines().next().unwrap().split(',').collect();
    let col = header.iter().position(|c| *c == "ticks").unwrap();
    let ticks: usize = trials
        .lines()
        .last()
        .unwrap()
        .split(',')
        .nth(col)
        .unwrap()
        .parse()
        .unwrap();
    assert_eq!(rows, ticks);
}
