//! What the server knows of each participant who reached the page
//! (`DATA/server/participants/ID.ron`): the page's token, the visits, how the visit stands
//! (taking part, declined, refused, returned), the Latin-square row the server assigned, and
//! what the page reported (consent, device, the platform's IDs). The recording itself is in
//! the participant's sessions folder.

use crate::config::Variant;
use crate::experiment::web_record::{Consent, DeviceReport, PlatformIds, WebRecord};
use serde::{Deserialize, Serialize};

/// How a participant's visit stands.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Standing {
    /// Started the protocol (agreed, where the study asks): holds a row and a place.
    #[default]
    Taking,
    /// Did not agree: nothing was recorded but the answer.
    Declined,
    /// The device check refused the browser: nothing was recorded but why.
    Refused { why: String },
    /// The experimenter marked the participant returned (left the study on the platform): the
    /// row and the place are free again, and the page's uploads are refused. What was recorded
    /// stays.
    Returned { at: u64 },
}

impl Standing {
    /// The status page's word.
    pub fn label(&self) -> String {
        match self {
            Standing::Taking => "taking part".into(),
            Standing::Declined => "declined consent".into(),
            Standing::Refused { why } => format!("device refused: {why}"),
            Standing::Returned { .. } => "returned".into(),
        }
    }
}

/// A participant as the server knows them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Contact {
    /// The page's token: every upload for this participant carries it (empty for one who
    /// declined or was refused, and so never started).
    pub token: String,
    /// Seconds since 1970 (UTC).
    pub first_contact: u64,
    pub last_contact: u64,
    pub variant: Variant,
    #[serde(default)]
    pub standing: Standing,
    /// The Latin-square row assigned at the start (records older than the field have none).
    #[serde(default)]
    pub row: Option<usize>,
    #[serde(default)]
    pub consent: Option<Consent>,
    #[serde(default)]
    pub device: Option<DeviceReport>,
    #[serde(default)]
    pub platform: PlatformIds,
    /// Why the server refused an upload for going past the participant's bound, if it did.
    #[serde(default)]
    pub over_budget: Option<String>,
}

impl Contact {
    /// A first contact that has not started (yet).
    pub fn first(variant: Variant, now: u64) -> Self {
        Self {
            token: String::new(),
            first_contact: now,
            last_contact: now,
            variant,
            standing: Standing::Taking,
            row: None,
            consent: None,
            device: None,
            platform: PlatformIds::default(),
            over_budget: None,
        }
    }

    /// Whether the participant holds a row and a place in the study.
    pub fn holds_place(&self) -> bool {
        self.standing == Standing::Taking && self.row.is_some()
    }

    /// What the page writes into `participant.ron`.
    pub fn web_record(&self) -> Option<WebRecord> {
        Some(WebRecord {
            row: self.row?,
            consent: self.consent.clone(),
            device: self.device.clone(),
            platform: self.platform.clone(),
        })
    }
}

/// The least used of `rows` rows among `taken` (the rows of those who hold a place), the
/// lowest of them on a tie: participants arriving one after another fill the rows in turn,
/// and a freed row is the next one given.
pub fn least_used_row(rows: usize, taken: impl IntoIterator<Item = usize>) -> usize {
    let mut count = vec![0usize; rows.max(1)];
    for r in taken {
        if let Some(c) = count.get_mut(r) {
            *c += 1;
        }
    }
    (0..count.len()).min_by_key(|&r| (count[r], r)).unwrap_or(0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_fill_in_turn_and_a_freed_row_is_given_next() {
        let mut taken = Vec::new();
        for _ in 0..12 {
            taken.push(least_used_row(4, taken.iter().copied()));
        }
        assert_eq!(taken, [0, 1, 2, 3, 0, 1, 2, 3, 0, 1, 2, 3]);
        taken.remove(6); // a participant on row 2 returned
        assert_eq!(least_used_row(4, taken.iter().copied()), 2);
        assert_eq!(least_used_row(0, []), 0);
    }

    #[test]
    fn a_record_older_than_the_standing_reads_as_taking_part() {
        let old = "(token:\"ab\",first_contact:1,last_contact:2,variant:nonlinear)";
        let c: Contact = ron::from_str(old).unwrap();
        assert_eq!(
            (&c.standing, c.row, c.holds_place()),
            (&Standing::Taking, None, false)
        );
    }
}
