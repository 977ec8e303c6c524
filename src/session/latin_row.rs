//! The participant's row of the protocol's Latin square: in the lab the number in the ID (the
//! native menu's rule, which the menu shows before "Run protocol"); online the study server's
//! assignment, which the protocol then follows ([`AssignedRow`]).

use super::recording::participant_protocol;
use crate::config::{ProtocolConfig, SceneConfig};
use crate::study::protocol::Stage;
use bevy::prelude::*;

/// The participant's row of a Latin square of `rows` rows, by the native menu's rule: the
/// number the ID's digits spell, modulo `rows` (`P07` -> 7 mod 4 = 3; no digit: 0). The
/// remainder is taken digit by digit, so an ID of any length has its row (a Prolific ID's 24
/// hexadecimal characters spell more digits than any integer holds). Online, the study server
/// assigns the row instead ([`RemotePlan::web`]).
pub fn latin_square_row(id: &str, rows: usize) -> usize {
    if rows == 0 {
        return 0;
    }
    id.chars()
        .filter_map(|c| c.to_digit(10))
        .fold(0, |r, d| (r * 10 + d as usize) % rows)
}

/// The Latin-square row a participant's protocol follows when it is not the ID's: the study
/// server's assignment (a participant's page), or `mbsc rehearse --row`.
#[derive(Resource, Debug, Clone, Copy, PartialEq, Eq)]
pub struct AssignedRow(pub usize);

/// The rows of the scene's Latin square.
pub fn latin_square_rows(cfg: &ProtocolConfig) -> usize {
    crate::study::protocol::latin_square(cfg.conditions.len()).len()
}

/// The menu's line about `id`'s protocol: the Latin-square row its ID gives (and why), and
/// the block order, so the experimenter sees both before "Run protocol".
pub fn protocol_summary(cfg: &SceneConfig, id: &str) -> String {
    if id.is_empty() {
        return String::new();
    }
    let rows = latin_square_rows(&cfg.protocol);
    let row = latin_square_row(id, rows);
    let p = participant_protocol(cfg, row, cfg.timing.ticks_per_second, Stage::Introduction);
    let digits: String = id.chars().filter(char::is_ascii_digit).collect();
    let digits = digits.trim_start_matches('0');
    let number = if digits.is_empty() { "0" } else { digits };
    let why = if digits.is_empty() && !id.chars().any(|c| c.is_ascii_digit()) {
        "the ID has no number".to_string()
    } else if number.len() > 4 || number.parse::<usize>().is_ok_and(|n| n >= rows) {
        format!("the number {number} in the ID, mod {rows}")
    } else {
        format!("the number {number} in the ID")
    };
    let order: Vec<&str> = p.block_conditions().iter().map(|c| c.label()).collect();
    format!(
        "Block order for {id} (Latin-square row {row}: {why}): {}, then Online",
        order.join(", ")
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_menu_names_the_row_and_the_block_order() {
        let cfg = SceneConfig::default();
        let s = protocol_summary(&cfg, "P07");
        assert!(
            s.starts_with(
                "Block order for P07 (Latin-square row 3: the number 7 in the ID, mod 4): "
            ),
            "{s}"
        );
        assert!(s.ends_with(", then Online"), "{s}");
        let s = protocol_summary(&cfg, "anna");
        assert!(s.contains("row 0: the ID has no number"), "{s}");
        assert_eq!(protocol_summary(&cfg, ""), "");
    }

    #[test]
    fn the_latin_square_row_is_the_number_in_the_id() {
        assert_eq!(latin_square_row("P07", 4), 3);
        assert_eq!(latin_square_row("lab-2_s12", 4), 212 % 4);
        assert_eq!(latin_square_row("anna", 4), 0);
        // More digits than a u64 holds: the remainder all the same, not row 0.
        let long = "6012345678901234567890ab";
        let digits: String = long.chars().filter(char::is_ascii_digit).collect();
        assert!(digits.parse::<u64>().is_err(), "{digits}");
        let by_hand = digits
            .bytes()
            .fold(0u32, |r, d| (r * 10 + u32::from(d - b'0')) % 4);
        assert_eq!(latin_square_row(long, 4), by_hand as usize);
        assert_eq!(latin_square_row("91", 4), 3);
        let s = protocol_summary(&SceneConfig::default(), long);
        assert!(
            s.contains(&format!(
                "row {by_hand}: the number {} in the ID, mod 4",
                digits.trim_start_matches('0')
            )),
            "{s}"
        );
    }
}
