//! One row of a run folder's CSV files as a line of text, written and read back by the one
//! definition every writer uses: the files' writer, a browser's outbox and the study server's
//! check of an upload. The rows themselves are `log`'s.

use super::log::{StepRow, TrialRow};
use serde::Serialize;
use std::io;

/// The serialising buffer of one row (a longer row is written in pieces into memory).
pub(crate) const ROW_BUFFER: usize = 512;

/// One row as a CSV line (with its newline), as the files hold it.
pub(crate) fn csv_line<R: Serialize>(r: &R) -> String {
    let mut buf = Vec::with_capacity(ROW_BUFFER);
    push_line(&mut buf, r).expect("a row serialises to memory");
    String::from_utf8(buf).expect("csv writes UTF-8")
}

pub(crate) fn push_line<R: Serialize>(buf: &mut Vec<u8>, r: &R) -> io::Result<()> {
    let mut w = csv::WriterBuilder::new()
        .has_headers(false)
        .buffer_capacity(ROW_BUFFER)
        .from_writer(buf);
    w.serialize(r)?;
    w.flush()
}

/// Reads one CSV line of a row type written by [`csv_line`] (the study server's check of an
/// upload): exactly one record, with the columns of the type's header.
pub(crate) fn parse_line<R: Serialize + serde::de::DeserializeOwned + Blank>(
    line: &str,
) -> Result<R, String> {
    let rows = parse_lines::<R>(line)?;
    match <[R; 1]>::try_from(rows) {
        Ok([r]) => Ok(r),
        Err(rows) => Err(format!("one row expected, {} found", rows.len())),
    }
}

/// Reads lines of a row type (without their header), each a whole line ending in a newline.
pub(crate) fn parse_lines<R: Serialize + serde::de::DeserializeOwned + Blank>(
    lines: &str,
) -> Result<Vec<R>, String> {
    if !lines.ends_with('\n') {
        return Err("a row must end with a newline".into());
    }
    if lines.contains('\r') || lines.contains('"') {
        return Err("rows are plain CSV lines (no quotes, no carriage returns)".into());
    }
    let mut text = header_line(&R::blank());
    text.extend_from_slice(lines.as_bytes());
    let mut r = csv::Reader::from_reader(text.as_slice());
    r.deserialize()
        .enumerate()
        .map(|(i, row)| row.map_err(|e| format!("row {}: {e}", i + 1)))
        .collect()
}

/// The row types of the run folders, each with an empty row for its header.
pub(crate) trait Blank {
    fn blank() -> Self;
}

impl<F: Default> Blank for StepRow<F> {
    fn blank() -> Self {
        StepRow::<F>::blank()
    }
}

impl<F: Default> Blank for TrialRow<F> {
    fn blank() -> Self {
        TrialRow::<F>::blank()
    }
}

/// The CSV header line of a row type: its serde field names, as `csv` writes them before the
/// first row.
pub(crate) fn header_line<R: Serialize>(blank: &R) -> Vec<u8> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.serialize(blank).expect("a row serialises to memory");
    let bytes = w.into_inner().expect("an in-memory writer flushes");
    let end = bytes
        .iter()
        .position(|&b| b == b'\n')
        .map_or(bytes.len(), |i| i + 1);
    bytes[..end].to_vec()
}
