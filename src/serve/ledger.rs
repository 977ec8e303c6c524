//! A participant's ledger (`DATA/server/ledger/ID.csv`, written and read by `store`): a line
//! before each change to the participant's folder and one after it, so a server killed in
//! between undoes the half-done change when it starts again. Its lines, through `csv` (no
//! header; each kind its own fields):
//! - `begin,KEY,TARGET,LENGTH,HASH`: upload KEY is about to change TARGET (a file inside the
//!   participant's folder, whose LENGTH it had, or -1 for one created or a folder);
//! - `done,KEY,HASH,TICKS,BYTES`: it was applied (TICKS: the ticks it added to its trial;
//!   BYTES: what it wrote; ledgers from before the bound have no BYTES);
//! - `void,KEY`: the begun change was undone at a start.
//!
//! What they add up to ([`Ledger`]): each upload's content hash, the ticks received per
//! trial, the trials ended, and the bound's counts.

use crate::bookkeeping::outbox::ItemKey;
use crate::error::Error;
use std::collections::{HashMap, HashSet};
use std::path::Path;

/// One line of a ledger.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum Line {
    Begin {
        key: ItemKey,
        target: String,
        len: i64,
        hash: String,
    },
    Done {
        key: ItemKey,
        hash: String,
        ticks: u32,
        bytes: u64,
    },
    Void {
        key: ItemKey,
    },
}

impl Line {
    /// The line as the file holds it, with its newline.
    pub(super) fn to_csv(&self) -> String {
        let fields: Vec<String> = match self {
            Line::Begin {
                key,
                target,
                len,
                hash,
            } => {
                vec![
                    "begin".into(),
                    key.to_string(),
                    target.clone(),
                    len.to_string(),
                    hash.clone(),
                ]
            }
            Line::Done {
                key,
                hash,
                ticks,
                bytes,
            } => {
                vec![
                    "done".into(),
                    key.to_string(),
                    hash.clone(),
                    ticks.to_string(),
                    bytes.to_string(),
                ]
            }
            Line::Void { key } => vec!["void".into(), key.to_string()],
        };
        let mut w = csv::WriterBuilder::new()
            .has_headers(false)
            .flexible(true)
            .from_writer(Vec::new());
        w.write_record(&fields)
            .expect("a ledger line writes to memory");
        String::from_utf8(w.into_inner().expect("a ledger line writes to memory"))
            .expect("a ledger line is UTF-8")
    }

    /// Appends the line to ledger file `path`, synced before it returns.
    pub(super) fn append_to(&self, path: &Path) -> crate::error::Result<()> {
        use std::io::Write;
        let mut f = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(path)
            .map_err(Error::io("open", path))?;
        f.write_all(self.to_csv().as_bytes())
            .and_then(|()| f.sync_data())
            .map_err(Error::io("append to", path))
    }

    /// Every whole line of a ledger's text; a line that does not read (a cut last line, the
    /// server killed as it wrote it) is left out.
    pub(super) fn read_all(text: &str) -> Vec<Line> {
        csv::ReaderBuilder::new()
            .has_headers(false)
            .flexible(true)
            .from_reader(text.as_bytes())
            .records()
            .filter_map(|r| r.ok().and_then(|r| Self::of_record(&r)))
            .collect()
    }

    fn of_record(r: &csv::StringRecord) -> Option<Line> {
        let key = r.get(1)?.parse().ok()?;
        Some(match r.get(0)? {
            "begin" => Line::Begin {
                key,
                target: r.get(2)?.to_string(),
                len: r.get(3)?.parse().ok()?,
                hash: r.get(4)?.to_string(),
            },
            "done" => Line::Done {
                key,
                hash: r.get(2)?.to_string(),
                ticks: r.get(3)?.parse().ok()?,
                bytes: r.get(4).map_or(Some(0), |b| b.parse().ok())?,
            },
            "void" => Line::Void { key },
            _ => return None,
        })
    }
}

/// One participant's applied uploads, as the ledger holds them.
#[derive(Debug, Default)]
pub(super) struct Ledger {
    /// Key -> content hash.
    pub(super) done: HashMap<ItemKey, String>,
    /// Ticks received per (run, trial).
    pub(super) ticks: HashMap<(String, u32), u32>,
    /// Trials whose row arrived, per run.
    pub(super) ended: HashSet<(String, u32)>,
    /// Trials started, every attempt (parts set aside included): the bound counts them.
    pub(super) started: u64,
    /// Bytes written into the participant's folder (parts set aside included).
    pub(super) bytes: u64,
}

impl Ledger {
    /// What `lines` add up to, and the change begun and never done (the server stopped inside
    /// it), if any.
    pub(super) fn of(lines: &[Line]) -> (Self, Option<Line>) {
        let mut ledger = Ledger::default();
        let mut open = None;
        for line in lines {
            match line {
                Line::Begin { .. } => open = Some(line.clone()),
                Line::Done {
                    key,
                    hash,
                    ticks,
                    bytes,
                } => {
                    open = None;
                    ledger.note_done(key, hash, *ticks, *bytes);
                }
                Line::Void { .. } => open = None,
            }
        }
        (ledger, open)
    }

    /// An applied upload: its hash, the ticks it added, its bytes, the trial it started or
    /// ended.
    pub(super) fn note_done(&mut self, key: &ItemKey, hash: &str, ticks: u32, bytes: u64) {
        self.done.insert(key.clone(), hash.to_string());
        self.bytes += bytes;
        match key {
            ItemKey::Started { .. } => self.started += 1,
            ItemKey::Steps { run, trial, from } => {
                let e = self.ticks.entry((run.clone(), *trial)).or_default();
                *e = (*e).max(from + ticks);
            }
            ItemKey::Trial { run, trial } => {
                self.ended.insert((run.clone(), *trial));
            }
            // The part moved aside with everything uploaded to it: its restart uploads to a
            // new folder of the same name, trial numbers from the first again.
            ItemKey::Aside { part, .. } => {
                self.done.retain(|k, _| {
                    matches!(k, ItemKey::Aside { .. } | ItemKey::File { .. })
                        || k.run() != Some(part)
                });
                self.ticks.retain(|(run, _), _| run != part);
                self.ended.retain(|(run, _)| run != part);
            }
            ItemKey::Open { .. } | ItemKey::File { .. } => {}
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiment::participant_folder::{INTRO, RECORD};

    #[test]
    fn a_ledgers_lines_read_back_and_add_up() {
        let key = |k: &str| k.parse::<ItemKey>().unwrap();
        let lines = [
            Line::Begin {
                key: key("open/intro"),
                target: INTRO.into(),
                len: -1,
                hash: "h0".into(),
            },
            Line::Done {
                key: key("open/intro"),
                hash: "h0".into(),
                ticks: 0,
                bytes: 0,
            },
            Line::Done {
                key: key("started/intro/0"),
                hash: "h1".into(),
                ticks: 0,
                bytes: 90,
            },
            Line::Done {
                key: key("steps/intro/0/0"),
                hash: "h2".into(),
                ticks: 60,
                bytes: 6000,
            },
            Line::Done {
                key: key("steps/intro/0/60"),
                hash: "h3".into(),
                ticks: 20,
                bytes: 2000,
            },
            Line::Done {
                key: key("trial/intro/0"),
                hash: "h4".into(),
                ticks: 0,
                bytes: 100,
            },
            Line::Begin {
                key: key("file/participant.ron"),
                target: RECORD.into(),
                len: -1,
                hash: "h5".into(),
            },
        ];
        let text: String = lines.iter().map(Line::to_csv).collect();
        assert!(
            text.starts_with("begin,open/intro,intro,-1,h0\ndone,open/intro,h0,0,0\n"),
            "{text}"
        );
        // A cut last line is left out; an old `done` without its bytes still reads.
        let read = Line::read_all(&format!(
            "{text}done,trial/intro/1,h6,0,0\ndone,steps/intro/1/0,h7,4\ndone,tri"
        ));
        assert_eq!(&read[..lines.len()], &lines[..]);
        assert_eq!(read.len(), lines.len() + 2);
        let (ledger, open) = Ledger::of(&read[..lines.len()]);
        assert_eq!(open, lines.last().cloned());
        assert_eq!(ledger.ticks[&(INTRO.to_string(), 0)], 80);
        assert!(ledger.ended.contains(&(INTRO.to_string(), 0)));
        assert_eq!((ledger.started, ledger.bytes), (1, 8190));
        // Set aside: the part's uploads are forgotten, the count of trials started is not.
        let mut ledger = ledger;
        ledger.note_done(&key("aside/intro/a1"), "h8", 0, 0);
        assert!(
            !ledger.done.contains_key(&key("open/intro"))
                && ledger.ticks.is_empty()
                && ledger.ended.is_empty()
        );
        assert_eq!(ledger.started, 1);
    }
}
