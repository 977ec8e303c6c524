//! The run's two CSV files: `steps.csv` (one row per tick) and `trials.csv` (one row per trial).
//!
//! `steps.csv` begins with SPEC section 10's columns, so every tool that reads the study's
//! trajectory format reads it. A run writes into a folder it creates itself: an existing folder
//! is refused, so no recorded data is ever overwritten.

use crate::config::{AllocationRule, Condition};
use crate::learning::data::Trajectory;
use crate::state::Outcome;
use crate::state::Phase;
use serde::{Deserialize, Serialize};
use std::fs::{self, File};
use std::io::{self, BufWriter};
use std::path::{Path, PathBuf};

/// One tick: the goal-relative state at the tick, the human's input, then what the autonomy
/// wanted, what was applied, which axes MDA admitted, and the condition. It begins with SPEC
/// section 10's columns (`learning::data::TRAJECTORY_COLUMNS`). `F` is `f32` as written;
/// tools read it back as `f64`, so the text's numbers are taken exactly as written.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct StepRow<F = f32> {
    pub trial: u32,
    pub step: u32,
    pub x: F,
    pub y: F,
    pub theta: F,
    pub xdot: F,
    pub ydot: F,
    pub thetadot: F,
    pub u1: F,
    pub u2: F,
    /// The autonomy's control (empty under User Only).
    pub ua1: Option<F>,
    pub ua2: Option<F>,
    /// The control that reached the engines.
    pub applied1: F,
    pub applied2: F,
    /// 1 when the human's input on that axis was let through.
    pub admitted1: u8,
    pub admitted2: u8,
    #[serde(with = "crate::config::log_name")]
    pub condition: Condition,
}

/// One trial: how it started and how it ended.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct TrialRow<F = f32> {
    pub trial: u32,
    #[serde(with = "crate::config::log_name")]
    pub condition: Condition,
    /// The protocol phase (`training`, `data`, `block1`..`block4`, `online`), or `free`.
    #[serde(with = "crate::state::phase_column")]
    pub phase: Option<Phase>,
    pub pilot: String,
    pub outcome: Outcome,
    /// Recorded ticks (rows of `steps.csv`).
    pub ticks: u32,
    pub seed: u64,
    /// The first recorded state (after the start push).
    pub x0: F,
    pub y0: F,
    pub theta0: F,
    pub xdot0: F,
    pub ydot0: F,
    pub thetadot0: F,
    /// The start force of the first step, N.
    pub force_x: F,
    pub force_y: F,
    /// The MDA rule the trial was flown under (SPEC 7: `per-axis`, the default, or
    /// `inner-product`); it matters only where an autonomy runs. Empty in logs from before
    /// the column existed.
    #[serde(default, with = "crate::config::log_name::option")]
    pub mda_rule: Option<AllocationRule>,
}

/// Writes a run's files; rows of a trial reach the disk when the trial ends.
pub struct RunWriter {
    dir: PathBuf,
    steps: csv::Writer<BufWriter<File>>,
    trials: csv::Writer<BufWriter<File>>,
}

impl RunWriter {
    /// Create `dir` (its parents may exist; `dir` itself must not) and the two files in it.
    pub fn create(dir: &Path) -> Result<Self, String> {
        if dir.exists() {
            return Err(format!(
                "output folder {} already exists; recorded data is never overwritten, so choose a new folder",
                dir.display()
            ));
        }
        if let Some(parent) = dir.parent().filter(|p| !p.as_os_str().is_empty()) {
            fs::create_dir_all(parent)
                .map_err(|e| format!("cannot create {}: {e}", parent.display()))?;
        }
        fs::create_dir(dir)
            .map_err(|e| format!("cannot create output folder {}: {e}", dir.display()))?;
        // Each file gets its header now, so a run stopped before its first trial ends still
        // leaves two readable (empty) tables.
        let open = |name: &str, header: &[u8]| -> Result<csv::Writer<BufWriter<File>>, String> {
            let path = dir.join(name);
            let mut f = File::create_new(&path)
                .map_err(|e| format!("cannot create {}: {e}", path.display()))?;
            io::Write::write_all(&mut f, header)
                .map_err(|e| format!("writing {}: {e}", path.display()))?;
            Ok(csv::WriterBuilder::new()
                .has_headers(false)
                .from_writer(BufWriter::new(f)))
        };
        Ok(Self {
            dir: dir.to_path_buf(),
            steps: open("steps.csv", &header_line(&StepRow::<f32>::blank()))?,
            trials: open("trials.csv", &header_line(&TrialRow::<f32>::blank()))?,
        })
    }

    /// A fresh folder under `root` named after the current UTC time (see [`fresh_dir`]).
    pub fn create_timestamped(root: &Path, prefix: &str) -> Result<Self, String> {
        Self::create(&fresh_dir(root, prefix)?)
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Append a finished trial: its rows, then its summary; both files are flushed.
    pub fn write_trial(&mut self, rows: &[StepRow], trial: &TrialRow) -> io::Result<()> {
        for r in rows {
            self.steps.serialize(r)?;
        }
        self.trials.serialize(trial)?;
        self.steps.flush()?;
        self.trials.flush()
    }
}

/// The CSV header line of a row type: its serde field names, as `csv` writes them before the
/// first row.
fn header_line<R: Serialize>(blank: &R) -> Vec<u8> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.serialize(blank).expect("a row serialises to memory");
    let bytes = w.into_inner().expect("an in-memory writer flushes");
    let end = bytes
        .iter()
        .position(|&b| b == b'\n')
        .map_or(bytes.len(), |i| i + 1);
    bytes[..end].to_vec()
}

impl<F: Default> StepRow<F> {
    /// A row of zeros (for the header).
    fn blank() -> Self {
        Self {
            trial: 0,
            step: 0,
            x: F::default(),
            y: F::default(),
            theta: F::default(),
            xdot: F::default(),
            ydot: F::default(),
            thetadot: F::default(),
            u1: F::default(),
            u2: F::default(),
            ua1: None,
            ua2: None,
            applied1: F::default(),
            applied2: F::default(),
            admitted1: 0,
            admitted2: 0,
            condition: Condition::UserOnly,
        }
    }
}

impl<F: Default> TrialRow<F> {
    /// A row of zeros (for the header).
    fn blank() -> Self {
        Self {
            trial: 0,
            condition: Condition::UserOnly,
            phase: None,
            pilot: String::new(),
            outcome: Outcome::Aborted,
            ticks: 0,
            seed: 0,
            x0: F::default(),
            y0: F::default(),
            theta0: F::default(),
            xdot0: F::default(),
            ydot0: F::default(),
            thetadot0: F::default(),
            force_x: F::default(),
            force_y: F::default(),
            mda_rule: None,
        }
    }
}

/// Every row of a run file (`steps.csv` or `trials.csv`), each checked whole: a cut or damaged
/// row is named with its line.
pub fn read_rows<R: serde::de::DeserializeOwned>(path: &Path) -> Result<Vec<R>, String> {
    let mut r = csv::Reader::from_path(path).map_err(|e| format!("{}: {e}", path.display()))?;
    r.deserialize()
        .map(|row| row.map_err(|e| format!("{}: {e}", path.display())))
        .collect()
}

/// A run folder's parameters file (`study.ron`, `power.ron`): `value` as pretty RON, written
/// when the file is new, accepted when it holds the same text, refused otherwise (`other`
/// says what differs, for the message), so every shard and resume writes one run into a folder.
pub fn claim_parameters<T: Serialize>(path: &Path, value: &T, other: &str) -> Result<(), String> {
    let text =
        ron::ser::to_string_pretty(value, ron::ser::PrettyConfig::default().struct_names(false))
            .map_err(|e| e.to_string())?;
    match fs::read_to_string(path) {
        Ok(old) if old == text => Ok(()),
        Ok(old) => Err(format!(
            "{} holds {other}, and recorded data is never overwritten: resume it with the same ones, or choose a new --out (first difference: {})",
            path.parent().unwrap_or(path).display(),
            first_difference(
                &old,
                &text,
                &path
                    .file_name()
                    .map_or(String::new(), |n| n.to_string_lossy().into_owned())
            )
        )),
        Err(_) => write_new_file(path, &text),
    }
}

/// The first field in which two pretty-printed RON texts differ, by its dotted path, with both
/// values: "`scene.trial.timeout_ticks` is None in study.ron, Some(600) now".
pub fn first_difference(old: &str, new: &str, file: &str) -> String {
    let (o, n): (Vec<&str>, Vec<&str>) = (old.lines().collect(), new.lines().collect());
    let Some(k) = (0..o.len().max(n.len())).find(|&i| o.get(i) != n.get(i)) else {
        return "none in the fields (the files differ in layout only)".into();
    };
    // The structs that enclose line k: each `name: (` above it, until its closing line.
    let mut path: Vec<(usize, String)> = Vec::new();
    for l in &n[..k.min(n.len())] {
        let indent = l.len() - l.trim_start().len();
        path.retain(|(d, _)| *d < indent);
        if let Some((name, rest)) = l.trim().split_once(':') {
            let rest = rest.trim();
            if rest.ends_with('(') || rest.ends_with('[') {
                let name = name.trim();
                // `population: Operators((`: the variant is part of the path.
                let variant = rest.trim_end_matches(['(', '[']);
                let step = if variant.is_empty() {
                    name.to_string()
                } else {
                    format!("{name}.{variant}")
                };
                path.push((indent, step));
            }
        }
    }
    let split = |l: Option<&&str>| {
        let t = l.map_or("", |l| l.trim()).trim_end_matches(',');
        match t.split_once(": ") {
            Some((name, v)) => (name.to_string(), v.to_string()),
            None => (String::new(), t.to_string()),
        }
    };
    let ((name_o, was), (name_n, now)) = (split(o.get(k)), split(n.get(k)));
    let name = if name_n.is_empty() { name_o } else { name_n };
    let mut dotted: Vec<String> = path.into_iter().map(|(_, s)| s).collect();
    if !name.is_empty() {
        dotted.push(name);
    }
    let show = |v: String| {
        if v.is_empty() {
            "nothing".to_string()
        } else {
            v
        }
    };
    format!(
        "`{}` is {} in {file}, {} now",
        dotted.join("."),
        show(was),
        show(now)
    )
}

/// Writes `text` to a file that must not exist yet (its folder is created if needed): model
/// files, reports and participant files are never written over.
pub fn write_new_file(path: &Path, text: &str) -> Result<(), String> {
    use std::io::Write;
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    }
    let mut f = fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(path)
        .map_err(|e| format!("cannot create {}: {e}", path.display()))?;
    f.write_all(text.as_bytes())
        .map_err(|e| format!("writing {}: {e}", path.display()))
}

/// A trial's logged rows as a trajectory (state and human input per tick).
pub fn trajectory(rows: &[StepRow]) -> Trajectory {
    Trajectory {
        trial: rows.first().map_or(0, |r| i64::from(r.trial)),
        x: rows
            .iter()
            .map(|r| [r.x, r.y, r.theta, r.xdot, r.ydot, r.thetadot].map(f64::from))
            .collect(),
        u: rows
            .iter()
            .map(|r| [f64::from(r.u1), f64::from(r.u2)])
            .collect(),
    }
}

/// A folder name under `root` that does not exist yet, after the current UTC time:
/// `<prefix>-20261212-063405`, with `-2`, `-3`, ... if that exists.
pub fn fresh_dir(root: &Path, prefix: &str) -> Result<PathBuf, String> {
    let stamp = utc_stamp(std::time::SystemTime::now());
    (1..1000)
        .map(|n| {
            root.join(if n == 1 {
                format!("{prefix}-{stamp}")
            } else {
                format!("{prefix}-{stamp}-{n}")
            })
        })
        .find(|p| !p.exists())
        .ok_or_else(|| format!("no free folder name under {}", root.display()))
}

/// `YYYYmmdd-HHMMSS` in UTC (a time before 1970 or past jiff's range reads as 1970).
pub fn utc_stamp(t: std::time::SystemTime) -> String {
    jiff::Timestamp::try_from(t)
        .unwrap_or(jiff::Timestamp::UNIX_EPOCH)
        .strftime("%Y%m%d-%H%M%S")
        .to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_first_difference_names_the_field_by_its_path_with_both_values() {
        let old = "(\n    seed: 1,\n    scene: (\n        trial: (\n            timeout_ticks: None,\n        ),\n        population: Operators((\n            lead: 0.3,\n        )),\n    ),\n)";
        let new = old.replace("timeout_ticks: None", "timeout_ticks: Some(600)");
        assert_eq!(
            first_difference(old, &new, "study.ron"),
            "`scene.trial.timeout_ticks` is None in study.ron, Some(600) now"
        );
        let new = old.replace("lead: 0.3", "lead: 0.25");
        assert_eq!(
            first_difference(old, &new, "study.ron"),
            "`scene.population.Operators.lead` is 0.3 in study.ron, 0.25 now"
        );
        let new = old.replace("seed: 1", "seed: 2");
        assert!(first_difference(old, &new, "s").starts_with("`seed` is 1 in s, 2 now"));
    }

    #[test]
    fn stamp_of_a_known_time() {
        let t = std::time::UNIX_EPOCH + std::time::Duration::from_secs(1_797_057_245);
        assert_eq!(utc_stamp(t), "20261212-063405");
        assert_eq!(utc_stamp(std::time::UNIX_EPOCH), "19700101-000000");
    }

    #[test]
    fn existing_folder_is_refused() {
        let tmp = tempfile::tempdir().unwrap();
        let err = RunWriter::create(tmp.path()).err().unwrap();
        assert!(err.contains("already exists"), "{err}");
        let w = RunWriter::create(&tmp.path().join("a/b")).unwrap();
        // Both headers are on disk before any trial, and a header-only file reads as no rows.
        let steps = fs::read_to_string(w.dir().join("steps.csv")).unwrap();
        assert!(
            steps.starts_with("trial,step,x,y,theta,xdot,ydot,thetadot,u1,u2,"),
            "{steps}"
        );
        assert!(steps.ends_with("condition\n"), "{steps}");
        let trials = fs::read_to_string(w.dir().join("trials.csv")).unwrap();
        assert!(
            trials.starts_with("trial,condition,phase,pilot,outcome,ticks,seed,"),
            "{trials}"
        );
        assert!(trials.ends_with(",mda_rule\n"), "{trials}");
        let rows: Vec<TrialRow<f64>> = csv::Reader::from_path(w.dir().join("trials.csv"))
            .unwrap()
            .deserialize()
            .collect::<Result<_, _>>()
            .unwrap();
        assert!(rows.is_empty());
    }
}
