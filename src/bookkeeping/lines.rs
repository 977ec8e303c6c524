//! One row of a run folder's CSV files as a line of text, written and read back by the one
//! definition every writer uses: the files' writer, a browser's outbox and the study server's
//! check of an upload. The rows themselves are `log`'s.
use crate::error::{Error, Result};

use super::log::{StepRow, TrialRow};
use crate::config::Named;
use serde::Serialize;
use std::io;

/// The serialising buffer of one row (a longer row is written in pieces into memory).
pub(crate) const ROW_BUFFER: usize = 512;

/// A row type of the run folders, written as one CSV line.
pub(crate) trait CsvRow: Serialize {
    /// Appends the row's line (with its newline) to `buf`: by default as `csv` serialises it.
    fn push_line(&self, buf: &mut Vec<u8>) -> io::Result<()> {
        push_line(buf, self)
    }
}

impl CsvRow for TrialRow {}

/// A step row is written once a tick per lander (a `csv` writer per row is a cost a study
/// feels: docs/performance.md), so it is written field by field, exactly as `csv` writes it: numbers by
/// `itoa` and `ryu` (the crates `csv` formats them with), `None` as an empty field, and the
/// condition by its name; none of them needs quotes. `tests::step_lines_are_csv_s` checks it
/// against `csv` on rows of every kind.
impl CsvRow for StepRow {
    fn push_line(&self, buf: &mut Vec<u8>) -> io::Result<()> {
        let mut int = itoa::Buffer::new();
        let mut float = ryu::Buffer::new();
        let field = |buf: &mut Vec<u8>, text: &str| {
            buf.extend_from_slice(text.as_bytes());
            buf.push(b',');
        };
        field(buf, int.format(self.trial));
        field(buf, int.format(self.step));
        for v in [
            self.x,
            self.y,
            self.theta,
            self.xdot,
            self.ydot,
            self.thetadot,
            self.u1,
            self.u2,
        ] {
            field(buf, float.format(v));
        }
        for v in [self.ua1, self.ua2] {
            field(buf, v.map_or("", |v| float.format(v)));
        }
        for v in [self.applied1, self.applied2] {
            field(buf, float.format(v));
        }
        field(buf, int.format(self.admitted1));
        field(buf, int.format(self.admitted2));
        buf.extend_from_slice(self.condition.as_str().as_bytes());
        buf.push(b'\n');
        Ok(())
    }
}

/// One row as a CSV line (with its newline), as the files hold it.
pub(crate) fn csv_line<R: CsvRow>(r: &R) -> String {
    let mut buf = Vec::with_capacity(ROW_BUFFER);
    r.push_line(&mut buf).expect("a row serialises to memory");
    String::from_utf8(buf).expect("csv writes UTF-8")
}

/// One row as `csv` serialises it, onto `buf`.
pub(crate) fn push_line<R: Serialize + ?Sized>(buf: &mut Vec<u8>, r: &R) -> io::Result<()> {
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
) -> Result<R> {
    let rows = parse_lines::<R>(line)?;
    match <[R; 1]>::try_from(rows) {
        Ok([r]) => Ok(r),
        Err(rows) => Err(Error::refused(format!(
            "one row expected, {} found",
            rows.len()
        ))),
    }
}

/// Reads lines of a row type (without their header), each a whole line ending in a newline.
pub(crate) fn parse_lines<R: Serialize + serde::de::DeserializeOwned + Blank>(
    lines: &str,
) -> Result<Vec<R>> {
    if !lines.ends_with('\n') {
        return Err(Error::refused("a row must end with a newline"));
    }
    if lines.contains('\r') || lines.contains('"') {
        return Err(Error::refused(
            "rows are plain CSV lines (no quotes, no carriage returns)",
        ));
    }
    let mut text = header_line(&R::blank());
    text.extend_from_slice(lines.as_bytes());
    let mut r = csv::Reader::from_reader(text.as_slice());
    r.deserialize()
        .enumerate()
        .map(|(i, row)| row.map_err(|e| Error::refused(format!("row {}: {e}", i + 1))))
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Condition;
    use strum::VariantArray;

    #[test]
    fn step_lines_are_csv_s() {
        let odd = [
            0.0f32,
            -0.0,
            1.0,
            -1.5e-7,
            3.402_823_5e38,
            f32::MIN_POSITIVE,
            123_456.79,
            f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
        ];
        let mut rows = 0;
        for (k, &c) in Condition::VARIANTS.iter().enumerate() {
            for (i, &v) in odd.iter().enumerate() {
                let w = odd[(i + k + 3) % odd.len()];
                let row = StepRow {
                    trial: (k * 1000 + i) as u32,
                    step: u32::MAX - i as u32,
                    x: v,
                    y: w,
                    theta: -v,
                    xdot: v * 0.5,
                    ydot: w / 3.0,
                    thetadot: 0.1 * i as f32,
                    u1: -w,
                    u2: v,
                    ua1: (i % 2 == 0).then_some(w),
                    ua2: (i % 3 != 0).then_some(-v),
                    applied1: w,
                    applied2: -0.25,
                    admitted1: (i % 2) as u8,
                    admitted2: u8::MAX - (i % 2) as u8,
                    condition: c,
                };
                let mut by_csv = Vec::new();
                push_line(&mut by_csv, &row).unwrap();
                assert_eq!(
                    csv_line(&row),
                    String::from_utf8(by_csv).unwrap(),
                    "{row:?}"
                );
                rows += 1;
            }
        }
        assert!(rows >= 20);
    }
}
