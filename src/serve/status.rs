//! The experimenter's view of an online study: each participant's phase, trials done and
//! last contact (`/status`), and the report on what arrived (`/report`).
use crate::error::{Error, Result};

use super::store::Store;
use crate::bookkeeping::run_folder::read_run_folder;
use crate::config::Named;
use crate::experiment::ParticipantFolder;
use crate::experiment::participant_folder::PARTS;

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
    /// How the visit stands (taking part, declined, device refused, returned).
    pub standing: String,
    /// The Latin-square row the server assigned.
    pub row: Option<usize>,
    pub holds_place: bool,
    /// Why an upload was refused past the participant's bound, if one was.
    pub over_budget: Option<String>,
}

/// Every participant the server heard from.
pub fn lines(store: &Store) -> Vec<Line> {
    store
        .contacts()
        .into_iter()
        .map(|(id, c)| {
            let folder = ParticipantFolder::of(&store.sessions, &id);
            let (mut counted, mut recorded, mut last) = (0, 0, None);
            for part in PARTS {
                if let Ok(r) = read_run_folder(&folder.part(part)) {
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
                standing: c.standing.label(),
                row: c.row,
                holds_place: c.holds_place(),
                over_budget: c.over_budget.clone(),
            }
        })
        .collect()
}

fn utc(secs: u64) -> String {
    jiff::Timestamp::from_second(secs as i64)
        .map(|t| t.strftime("%Y-%m-%d %H:%M:%S UTC").to_string())
        .unwrap_or_default()
}

/// Each Latin-square row's count of participants who hold a place.
pub fn row_counts(store: &Store, lines: &[Line]) -> Vec<usize> {
    let mut n = vec![0; store.rules.rows.max(1)];
    for r in lines.iter().filter(|l| l.holds_place).filter_map(|l| l.row) {
        if let Some(c) = n.get_mut(r) {
            *c += 1;
        }
    }
    n
}

/// Text for HTML (IDs are letters, digits, - and _; the reasons are the server's own words).
fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The status page (HTML). Its links and forms carry the experimenter's key.
pub fn page(store: &Store, key: &str) -> String {
    let all = lines(store);
    let rows: String = all
        .iter()
        .map(|l| {
            let returned = if l.holds_place {
                format!(
                    "<form method=\"post\" action=\"/status/return?key={key}&amp;participant={}\" onsubmit=\"return confirm('Mark {} returned? Their row and place are freed; what they recorded stays.')\"><button>mark returned</button></form>",
                    l.id, l.id
                )
            } else {
                String::new()
            };
            format!(
                "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{returned}</td></tr>\n",
                l.id,
                esc(&l.standing),
                l.row.map_or("-".to_string(), |r| r.to_string()),
                l.variant,
                l.phase,
                l.counted,
                l.recorded,
                utc(l.last_contact),
                l.over_budget.as_deref().map_or(String::new(), |w| format!("<b>over its bound</b>: {}", esc(w))),
            )
        })
        .collect();
    let counts = row_counts(store, &all);
    let placed: usize = counts.iter().sum();
    let count_cells: String = counts
        .iter()
        .enumerate()
        .map(|(r, n)| format!("<td>row {r}: {n}</td>"))
        .collect();
    let declined = all
        .iter()
        .filter(|l| l.standing == "declined consent")
        .count();
    let refused = all
        .iter()
        .filter(|l| l.standing.starts_with("device refused"))
        .count();
    let returned = all.iter().filter(|l| l.standing == "returned").count();
    let over = all.iter().filter(|l| l.over_budget.is_some()).count();
    format!(
        "<!doctype html>\n<html><head><meta charset=\"utf-8\"><title>mbsc: study status</title>\n\
<meta http-equiv=\"refresh\" content=\"10\">\n\
<style>body{{font-family:sans-serif;margin:2em}}table{{border-collapse:collapse}}td,th{{border:1px solid #999;padding:4px 10px;text-align:left}}form{{margin:0}}</style></head>\n\
<body><h1>Study status</h1>\n<p>{placed} of {} places taken; {declined} declined consent, {refused} refused by the device check, {returned} returned, {over} over their upload bound. The page refreshes every 10 s. \
<a href=\"/report?key={key}\">Download the report</a> (on the participants whose sessions are whole).</p>\n\
<h2>Latin-square rows (those who hold a place)</h2>\n<table><tr>{count_cells}</tr></table>\n\
<h2>Participants</h2>\n\
<table><tr><th>participant</th><th>standing</th><th>row</th><th>variant</th><th>phase</th><th>trials counted</th><th>trials recorded</th><th>last contact</th><th>bound</th><th></th></tr>\n{rows}</table>\n\
<p>Recorded under <code>{}</code>: <code>mbsc report --in {}</code> reads it.</p></body></html>\n",
        store.rules.max_participants,
        store.sessions.display(),
        store.sessions.display()
    )
}

/// `mbsc report` on what arrived, into a new folder under `DATA/server/`; its `report.md`.
pub fn report(store: &Store) -> Result<String> {
    let out = crate::bookkeeping::files::fresh_dir(store.server_dir(), "report")?;
    // While the study runs, some participants are not whole yet: the report is on those who
    // are, with the completeness table.
    crate::analysis::report::run(&store.sessions, &out, true)?;
    std::fs::read_to_string(out.join("report.md")).map_err(Error::io("read", out.join("report.md")))
}
