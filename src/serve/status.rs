//! The experimenter's view of an online study: each participant's phase, trials done and
//! last contact (`/status`), and the report on what arrived (`/report`).

use super::store::Store;
use crate::bookkeeping::outbox::PARTS;
use crate::bookkeeping::run_folder::read_run_folder;
use crate::config::Named;
use crate::session::recording::participant_dir;

/// One participant's line.
#[derive(Debug, Clone, PartialEq)]
pub struct Line {
    pub id: String,
    /// The phase of the last trial recorded ("training", "block 2", ...), or "not started".
    pub phase: String,
    /// Trials the protocol counted, and all trials recorded.
    pub counted: usize,
    pub recorded: usize,
    pub last_contact: u64,
    pub variant: String,
}

/// Every participant the server heard from.
pub fn lines(store: &Store) -> Vec<Line> {
    store
        .contacts()
        .into_iter()
        .map(|(id, c)| {
            let dir = participant_dir(&store.sessions, &id);
            let (mut counted, mut recorded, mut last) = (0, 0, None);
            for part in PARTS {
                if let Ok(r) = read_run_folder(&dir.join(part)) {
                    counted += r.counted().count();
                    recorded += r.trials.len();
                    if let Some(t) = r.trials.iter().max_by_key(|t| t.row.trial)
                        && last.as_ref().is_none_or(|(n, _)| t.row.trial > *n)
                    {
                        last = Some((t.row.trial, t.row.phase));
                    }
                }
            }
            let phase = match last {
                None => "not started".to_string(),
                Some((_, Some(p))) => p.label(),
                Some((_, None)) => "free play".to_string(),
            };
            Line {
                id,
                phase,
                counted,
                recorded,
                last_contact: c.last_contact,
                variant: c.variant.as_str().to_string(),
            }
        })
        .collect()
}

fn utc(secs: u64) -> String {
    jiff::Timestamp::from_second(secs as i64)
        .map(|t| t.strftime("%Y-%m-%d %H:%M:%S UTC").to_string())
        .unwrap_or_default()
}

/// The status page (HTML). Its links carry the experimenter's key.
pub fn page(store: &Store, key: &str) -> String {
    let rows: String = lines(store)
        .iter()
        .map(|l| {
            format!(
                "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
                l.id,
                l.variant,
                l.phase,
                l.counted,
                l.recorded,
                utc(l.last_contact)
            )
        })
        .collect();
    let n = store.contacts().len();
    format!(
        "<!doctype html>\n<html><head><meta charset=\"utf-8\"><title>mbsc: study status</title>\n\
<meta http-equiv=\"refresh\" content=\"10\">\n\
<style>body{{font-family:sans-serif;margin:2em}}table{{border-collapse:collapse}}td,th{{border:1px solid #999;padding:4px 10px;text-align:left}}</style></head>\n\
<body><h1>Study status</h1>\n<p>{n} participants have started. The page refreshes every 10 s. \
<a href=\"/report?key={key}\">Download the report</a> (on the participants whose sessions are whole).</p>\n\
<table><tr><th>participant</th><th>variant</th><th>phase</th><th>trials counted</th><th>trials recorded</th><th>last contact</th></tr>\n{rows}</table>\n\
<p>Recorded under <code>{}</code>: <code>mbsc report --in {}</code> reads it.</p></body></html>\n",
        store.sessions.display(),
        store.sessions.display()
    )
}

/// `mbsc report` on what arrived, into a new folder under `DATA/server/`; its `report.md`.
pub fn report(store: &Store) -> Result<String, String> {
    let out = crate::bookkeeping::files::fresh_dir(store.server_dir(), "report")?;
    // While the study runs, some participants are not whole yet: the report is on those who
    // are, with the completeness table.
    crate::analysis::report::run(&store.sessions, &out, true)?;
    std::fs::read_to_string(out.join("report.md"))
        .map_err(|e| format!("{}: {e}", out.join("report.md").display()))
}
