//! A run folder: one run of one command (`study`, `compare`, `power`, `calibrate`), written by
//! any number of shards and resumes. Every such command opens its folder here, and nothing
//! else writes a run folder's parameters file.
//!
//! - [`RunKind`]: what each command's folder holds (one definition per layout), and the refusal
//!   of any other folder, above all one holding a person's sessions.
//! - [`RunFolder::open`]: refuses a foreign folder, creates it, and claims its parameters file
//!   ([`super::claim`]): shards started at the same instant agree, or are refused with the
//!   first difference.
//! - [`RunFolder::pending`]: this shard's items not yet whole (existing ones refused unless
//!   `--resume`, which redoes half-written ones).
//! - [`RunFolder::write_result`]: a result file written whole (beside, then renamed).
//! - [`RunFolder::publish`]: a summary that whichever shard finishes last writes; two writing
//!   it at once agree file for file.

use super::claim::{CLAIM_PREFIX, claim_parameters};
use super::participant_record::{ParticipantKind, participant_kind};
use super::shard::Shard;
use crate::error::{Error, Result};
use crate::learning::model_file::ModelSource;
use serde::Serialize;
use std::fs;
use std::io;
use std::path::{Path, PathBuf};

/// What one command's run folder holds: its parameters file, then its other entries (exact
/// names, or prefixes ending in `*`, or suffixes starting with `*`). Each command's room
/// defines its own (`study::runner::STUDY_RUN`, `compare::COMPARE_RUN`, `power::POWER_RUN`,
/// `calibrate::CALIBRATE_RUN`).
#[derive(Debug)]
pub(crate) struct RunKind {
    /// The command, for messages (`study`).
    pub(crate) command: &'static str,
    /// The run, for messages ("a stopped comparison").
    pub(crate) noun: &'static str,
    /// The parameters file every shard and resume claims.
    pub(crate) parameters: &'static str,
    /// Its other entries.
    pub(crate) entries: &'static [&'static str],
}

/// Where a run goes and which part of it this process does: `--out`, `--shard`, `--resume`.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct RunTarget {
    pub(crate) out: PathBuf,
    pub(crate) shard: Shard,
    /// Finish a stopped run: keep its whole items, redo the others.
    pub(crate) resume: bool,
}

impl RunTarget {
    /// The whole run into `out`, from the start.
    pub(crate) fn whole(out: impl Into<PathBuf>) -> Self {
        Self {
            out: out.into(),
            shard: Shard::WHOLE,
            resume: false,
        }
    }
}

impl RunKind {
    fn owns(&self, name: &str) -> bool {
        // A claim or a summary in flight (see `claim`, `RunFolder::publish`).
        if name.starts_with(CLAIM_PREFIX) || name == self.parameters {
            return true;
        }
        self.entries.iter().any(|e| {
            if let Some(prefix) = e.strip_suffix('*') {
                name.starts_with(prefix)
            } else if let Some(suffix) = e.strip_prefix('*') {
                name.ends_with(suffix)
            } else {
                name == *e
            }
        })
    }

    /// Refuses `out` when it holds a person's session, or anything this command does not
    /// write; a new or empty folder, or one of this command's runs, is accepted (its
    /// parameters file then decides whether the run is the same). Nothing is written.
    pub(crate) fn refuse_foreign(&self, out: &Path) -> Result<()> {
        let Ok(entries) = fs::read_dir(out) else {
            if out.exists() && !out.is_dir() {
                return Err(Error::refused(format!(
                    "{} is a file, not a folder",
                    out.display()
                )));
            }
            return Ok(());
        };
        let mut names: Vec<String> = entries
            .filter_map(Result::ok)
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        let people: Vec<&String> = names
            .iter()
            .filter(|n| {
                let d = out.join(n);
                super::ParticipantFolder::is_one(&d)
                    && participant_kind(&d) == ParticipantKind::Person
            })
            .collect();
        if !people.is_empty() {
            return Err(Error::PeopleData {
                folder: out.to_path_buf(),
                people: join(&people),
                command: self.command,
            });
        }
        let foreign: Vec<&String> = names.iter().filter(|n| !self.owns(n)).collect();
        if !foreign.is_empty() {
            return Err(Error::ForeignFolder {
                folder: out.to_path_buf(),
                entries: join(&foreign),
                command: self.command,
            });
        }
        Ok(())
    }
}

fn join(names: &[&String]) -> String {
    const SHOWN: usize = 5;
    let mut s: Vec<&str> = names.iter().take(SHOWN).map(|n| n.as_str()).collect();
    let more = names.len().saturating_sub(SHOWN);
    let extra = format!("and {more} more");
    if more > 0 {
        s.push(&extra);
    }
    s.join(", ")
}

/// An opened run folder: its parameters are claimed, so what this process writes belongs to
/// the same run as every other shard's.
#[derive(Debug)]
pub(crate) struct RunFolder<'a> {
    kind: &'static RunKind,
    target: &'a RunTarget,
}

impl<'a> RunFolder<'a> {
    /// Opens `target.out` for a run of `kind` with `parameters`: refuses a foreign folder, and
    /// with `--resume` one this command did not begin; creates it; checks the Expert model
    /// against the one recorded (`expert`: its source, and where it was read, for the
    /// message); claims the parameters file (`other` says what a refusal means).
    pub(crate) fn open<T: Serialize>(
        kind: &'static RunKind,
        target: &'a RunTarget,
        parameters: &T,
        other: &str,
        expert: (&ModelSource, &str),
    ) -> Result<Self> {
        let out = &target.out;
        kind.refuse_foreign(out)?;
        let file = out.join(kind.parameters);
        if target.resume {
            let has_entries = fs::read_dir(out).is_ok_and(|mut d| d.next().is_some());
            if has_entries && !file.exists() {
                return Err(Error::NotBegun {
                    folder: out.clone(),
                    parameters: kind.parameters,
                    command: kind.command,
                });
            }
        }
        fs::create_dir_all(out).map_err(Error::io("create", out))?;
        if target.resume && target.shard.is_whole() {
            remove_left_in_flight(out)?;
        }
        expert.0.check_recorded(&file, expert.1)?;
        claim_parameters(&file, parameters, other)?;
        Ok(Self { kind, target })
    }

    pub(crate) fn out(&self) -> &Path {
        &self.target.out
    }

    /// This shard's items of `all` (by position) that are not done: an item whose `place`
    /// does not exist is to do; one that exists is refused unless `--resume`, which keeps it
    /// when `whole` says so and otherwise removes it to do again (giving the same files as an
    /// uninterrupted run).
    pub(crate) fn pending<T>(
        &self,
        all: Vec<T>,
        place: impl Fn(&T) -> PathBuf,
        whole: impl Fn(&T) -> bool,
    ) -> Result<Vec<T>> {
        let mut out = Vec::new();
        for item in self.target.shard.pick(all) {
            let p = place(&item);
            if !p.exists() {
                out.push(item);
            } else if !self.target.resume {
                return Err(Error::Exists {
                    path: p,
                    noun: self.kind.noun,
                });
            } else if !whole(&item) {
                let removed = if p.is_dir() {
                    fs::remove_dir_all(&p)
                } else {
                    fs::remove_file(&p)
                };
                removed.map_err(Error::io("redo", p))?;
                out.push(item);
            }
        }
        Ok(out)
    }

    /// Writes a result file whole or not at all: beside `path`, then renamed into place, so a
    /// stopped process leaves no half-written result (a resume does the item again).
    pub(crate) fn write_result(&self, path: &Path, text: &str) -> Result<()> {
        let part = path.with_extension(
            path.extension()
                .map_or("part".into(), |x| format!("{}.part", x.to_string_lossy())),
        );
        let _ = fs::remove_file(&part);
        crate::bookkeeping::files::write_new_file(&part, text)?;
        fs::rename(&part, path).map_err(Error::io("write", path))
    }

    /// Publishes a summary: `write` writes its files into a folder of its own, then each is
    /// linked into the run folder, `last` at the end (so `last` there means the summary is
    /// whole). A file already there must hold the same bytes: shards finishing at the same
    /// instant both publish, and agree. Returns whether this call put `last` in place.
    pub(crate) fn publish(
        &self,
        last: &str,
        write: impl FnOnce(&Path) -> Result<()>,
    ) -> Result<bool> {
        static COUNTER: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
        let n = COUNTER.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let out = self.out();
        let tmp = out.join(format!("{CLAIM_PREFIX}summary-{}-{n}", std::process::id()));
        fs::create_dir_all(&tmp).map_err(Error::io("create", &tmp))?;
        let linked = write(&tmp).and_then(|()| link_all(&tmp, out, last));
        let _ = fs::remove_dir_all(&tmp);
        linked
    }
}

/// A process that died while claiming or publishing left its temporary file or folder; a
/// resume of the whole run (no other shard runs then) removes them.
fn remove_left_in_flight(out: &Path) -> Result<()> {
    let Ok(entries) = fs::read_dir(out) else {
        return Ok(());
    };
    for e in entries.filter_map(std::result::Result::ok) {
        if !e.file_name().to_string_lossy().starts_with(CLAIM_PREFIX) {
            continue;
        }
        let p = e.path();
        let removed = if p.is_dir() {
            fs::remove_dir_all(&p)
        } else {
            fs::remove_file(&p)
        };
        removed.map_err(Error::io("remove", &p))?;
    }
    Ok(())
}

/// Links every file of `from` into `to`, `last` at the end; a file already in `to` must hold
/// the same bytes. Returns whether `last` was new.
fn link_all(from: &Path, to: &Path, last: &str) -> Result<bool> {
    let mut names: Vec<String> = fs::read_dir(from)
        .map_err(Error::io("read", from))?
        .filter_map(Result::ok)
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    names.sort_by_key(|n| (n == last, n.clone()));
    let mut new_last = false;
    for name in names {
        let (src, dst) = (from.join(&name), to.join(&name));
        match fs::hard_link(&src, &dst) {
            Ok(()) => new_last |= name == last,
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => {
                let same = fs::read(&src)
                    .ok()
                    .zip(fs::read(&dst).ok())
                    .is_some_and(|(a, b)| a == b);
                if !same {
                    return Err(Error::refused(format!(
                        "{} holds another {name} than this run's; recorded results are never overwritten",
                        to.display()
                    )));
                }
            }
            Err(e) => return Err(Error::io("write", &dst)(e)),
        }
    }
    Ok(new_last)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::power::POWER_RUN;
    use crate::study::runner::STUDY_RUN;

    #[test]
    fn a_folder_is_accepted_only_when_new_empty_or_the_commands_own() {
        let tmp = tempfile::tempdir().unwrap();
        let out = tmp.path().join("out");
        assert!(STUDY_RUN.refuse_foreign(&out).is_ok(), "new");
        fs::create_dir(&out).unwrap();
        assert!(STUDY_RUN.refuse_foreign(&out).is_ok(), "empty");
        fs::write(out.join("study.ron"), "()").unwrap();
        fs::create_dir(out.join("participant-00")).unwrap();
        assert!(STUDY_RUN.refuse_foreign(&out).is_ok(), "its own");
        let e = POWER_RUN.refuse_foreign(&out).unwrap_err().to_string();
        assert!(
            e.contains("study.ron") && e.contains("did not write"),
            "{e}"
        );
        // A person's folder: refused by name, whatever else the folder holds.
        fs::create_dir_all(out.join("P01/intro")).unwrap();
        let e = STUDY_RUN.refuse_foreign(&out).unwrap_err();
        assert!(
            matches!(e, Error::PeopleData { ref people, .. } if people == "P01"),
            "{e}"
        );
    }

    #[test]
    fn summaries_published_at_once_agree_and_a_different_one_is_refused() {
        let tmp = tempfile::tempdir().unwrap();
        let target = RunTarget::whole(tmp.path().join("run"));
        fs::create_dir_all(&target.out).unwrap();
        let folder = RunFolder {
            kind: &POWER_RUN,
            target: &target,
        };
        let put = |text: &'static str| {
            move |d: &Path| {
                fs::write(d.join("power.json"), text).unwrap();
                fs::write(d.join("power.md"), text).unwrap();
                Ok(())
            }
        };
        let news: Vec<bool> = std::thread::scope(|s| {
            let hs: Vec<_> = (0..6)
                .map(|_| s.spawn(|| folder.publish("power.md", put("same")).unwrap()))
                .collect();
            hs.into_iter().map(|h| h.join().unwrap()).collect()
        });
        assert_eq!(news.iter().filter(|n| **n).count(), 1, "{news:?}");
        assert_eq!(
            fs::read_to_string(target.out.join("power.md")).unwrap(),
            "same"
        );
        let e = folder
            .publish("power.md", put("other"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("another power.json"), "{e}");
        let names: Vec<String> = fs::read_dir(&target.out)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert_eq!(names.len(), 2, "no temporary folder left: {names:?}");
    }

    #[test]
    fn pending_items_refuse_a_rerun_and_resume_redoes_the_unfinished() {
        let tmp = tempfile::tempdir().unwrap();
        let mut target = RunTarget::whole(tmp.path().join("run"));
        let place = |t: &RunTarget, k: &usize| t.out.join(format!("item-{k}"));
        fs::create_dir_all(place(&target, &1)).unwrap();
        fs::create_dir_all(place(&target, &2)).unwrap();
        let folder = RunFolder {
            kind: &STUDY_RUN,
            target: &target,
        };
        let e = folder
            .pending(vec![0, 1, 2, 3], |k| place(&target, k), |_| true)
            .unwrap_err();
        assert!(
            matches!(e, Error::Exists { ref path, .. } if path.ends_with("item-1")),
            "{e}"
        );
        let e = e.to_string();
        assert!(e.contains("stopped study with --resume"), "{e}");
        target.resume = true;
        target.shard = Shard::new(0, 2).unwrap();
        let folder = RunFolder {
            kind: &STUDY_RUN,
            target: &target,
        };
        // Shard 0/2 owns items 0 and 2; item 2 is half-written.
        let todo = folder
            .pending(vec![0, 1, 2, 3], |k| place(&target, k), |k| *k != 2)
            .unwrap();
        assert_eq!(todo, [0, 2]);
        assert!(
            !place(&target, &2).exists(),
            "the half-written item is removed"
        );
    }
}
