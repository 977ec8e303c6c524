//! The main menu as a plain value: the items, the cursor, what each action does, and the checks
//! that refuse a bad start (an empty or odd participant ID, a condition without its model).

use crate::config::AllocationRule;
use crate::config::Condition;
use crate::config::Hand;
use crate::config::Variant;
use strum::VariantArray;

/// What the player or experimenter asked for, from any device.
#[derive(Debug, Clone, PartialEq)]
pub enum MenuAction {
    Up,
    Down,
    Left,
    Right,
    /// Enter / pad South / a click.
    Activate,
    /// A typed character (keyboard only).
    Type(char),
    Backspace,
    /// Jump the cursor to an item (a mouse hover or click).
    Select(usize),
}

/// Which kind of session the menu starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// One condition, trials until stopped.
    FreePlay,
    /// The whole study protocol for this participant.
    Protocol,
}

/// The timing presets.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Timing {
    /// 10 ticks per second of wall time (the study).
    Study,
    /// 50 ticks per second (real time).
    RealTime,
}

impl Timing {
    /// The preset's pace: the study scene's or the real-time scene's.
    pub fn ticks_per_second(self) -> f64 {
        match self {
            Timing::Study => {
                crate::config::SceneConfig::default()
                    .timing
                    .ticks_per_second
            }
            Timing::RealTime => {
                crate::config::SceneConfig::realtime()
                    .timing
                    .ticks_per_second
            }
        }
    }
}

/// The menu's lines.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Item {
    Participant,
    Hand,
    Invert,
    DeadZone,
    Condition,
    Variant,
    Allocation,
    Timing,
    FreePlay,
    Protocol,
    Quit,
}

pub const ITEMS: [Item; 11] = [
    Item::Participant,
    Item::Hand,
    Item::Invert,
    Item::DeadZone,
    Item::Condition,
    Item::Variant,
    Item::Allocation,
    Item::Timing,
    Item::FreePlay,
    Item::Protocol,
    Item::Quit,
];

/// What a menu action led to.
#[derive(Debug, Clone, PartialEq)]
pub enum MenuEvent {
    Start(Mode),
    Quit,
}

/// The menu's state.
#[derive(Debug, Clone, PartialEq)]
pub struct MenuModel {
    pub cursor: usize,
    pub participant: String,
    pub hand: Hand,
    pub invert_side_axis: bool,
    pub dead_zone: f64,
    pub condition: Condition,
    pub variant: Variant,
    /// How the controls combine (SPEC 7's per-axis MDA by default).
    pub rule: AllocationRule,
    pub timing: Timing,
    /// The last refusal or notice, shown under the menu.
    pub message: Option<String>,
}

impl Default for MenuModel {
    fn default() -> Self {
        Self {
            // The menu opens on the participant ID: the first thing an experimenter sets.
            cursor: 0,
            participant: "P01".into(),
            hand: Hand::Right,
            invert_side_axis: true,
            dead_zone: 0.05,
            condition: Condition::UserOnly,
            variant: Variant::Nonlinear,
            rule: AllocationRule::PerAxis,
            timing: Timing::Study,
            message: None,
        }
    }
}

pub use crate::experiment::participant_folder::{MAX_ID_LEN, check_participant_id};

/// The most characters the ID line takes while typing (so a long ID is seen whole, and
/// refused).
const MAX_TYPED: usize = 64;

/// Steps the number at the end of `id` by `d` (P01 -> P02), so a pad alone can pick an ID.
fn step_id(id: &str, d: i64) -> String {
    let digits = id.chars().rev().take_while(|c| c.is_ascii_digit()).count();
    let (head, tail) = id.split_at(id.len() - digits);
    let n: i64 = tail.parse().unwrap_or(0);
    let width = tail.len().max(2);
    let head = if head.is_empty() && tail.is_empty() {
        "P"
    } else {
        head
    };
    format!("{head}{:0width$}", (n + d).max(0))
}

fn cycle<T: Copy + PartialEq>(all: &[T], now: T, d: i64) -> T {
    let i = all.iter().position(|x| *x == now).unwrap_or(0) as i64;
    all[(i + d).rem_euclid(all.len() as i64) as usize]
}

impl MenuModel {
    pub fn item(&self) -> Item {
        ITEMS[self.cursor]
    }

    /// Applies an action. `has_model(condition)` says whether the condition can run.
    pub fn apply(
        &mut self,
        action: MenuAction,
        has_model: &dyn Fn(&str, Condition) -> bool,
    ) -> Option<MenuEvent> {
        let n = ITEMS.len();
        // A refusal or notice is about the settings it was given: changing one clears it.
        if matches!(
            action,
            MenuAction::Left | MenuAction::Right | MenuAction::Type(_) | MenuAction::Backspace
        ) {
            self.message = None;
        }
        match action {
            MenuAction::Up => self.cursor = (self.cursor + n - 1) % n,
            MenuAction::Down => self.cursor = (self.cursor + 1) % n,
            MenuAction::Select(i) => self.cursor = i.min(n - 1),
            MenuAction::Left | MenuAction::Right => {
                let d = if action == MenuAction::Left { -1 } else { 1 };
                match self.item() {
                    Item::Participant => self.participant = step_id(&self.participant, d),
                    Item::Hand => {
                        self.hand = if self.hand == Hand::Right {
                            Hand::Left
                        } else {
                            Hand::Right
                        }
                    }
                    Item::Invert => self.invert_side_axis = !self.invert_side_axis,
                    Item::DeadZone => {
                        self.dead_zone = ((self.dead_zone + 0.05 * d as f64) * 100.0)
                            .round()
                            .clamp(0.0, 50.0)
                            / 100.0
                    }
                    Item::Condition => {
                        self.condition = cycle(Condition::VARIANTS, self.condition, d)
                    }
                    Item::Variant => self.variant = cycle(Variant::VARIANTS, self.variant, d),
                    Item::Allocation => self.rule = cycle(AllocationRule::VARIANTS, self.rule, d),
                    Item::Timing => {
                        self.timing = cycle(&[Timing::Study, Timing::RealTime], self.timing, d)
                    }
                    _ => {}
                }
            }
            MenuAction::Type(c) => {
                if self.item() == Item::Participant
                    && !c.is_control()
                    && self.participant.chars().count() < MAX_TYPED
                {
                    self.participant.push(c);
                    if self.participant.chars().count() > MAX_ID_LEN {
                        self.message = check_participant_id(&self.participant)
                            .err()
                            .map(|e| e.to_string());
                    }
                }
            }
            MenuAction::Backspace => {
                if self.item() == Item::Participant {
                    self.participant.pop();
                }
            }
            MenuAction::Activate => match self.item() {
                Item::FreePlay | Item::Protocol => {
                    let mode = if self.item() == Item::FreePlay {
                        Mode::FreePlay
                    } else {
                        Mode::Protocol
                    };
                    if let Err(e) = check_participant_id(&self.participant) {
                        self.message = Some(e.to_string());
                        return None;
                    }
                    if mode == Mode::FreePlay && !has_model(&self.participant, self.condition) {
                        self.message = Some(format!(
                            "{} needs a model for {}, and there is none yet{}",
                            self.condition.label(),
                            self.participant,
                            if self.condition == Condition::Individual {
                                " (run the protocol's data collection first)"
                            } else {
                                ""
                            }
                        ));
                        return None;
                    }
                    self.message = None;
                    return Some(MenuEvent::Start(mode));
                }
                Item::Quit => return Some(MenuEvent::Quit),
                _ => return self.apply(MenuAction::Right, has_model),
            },
        }
        None
    }

    /// The text of each line, for the window and for tests.
    pub fn lines(&self) -> Vec<String> {
        ITEMS
            .iter()
            .map(|i| match i {
                Item::Participant => format!("Participant ID   {}", self.participant),
                Item::Hand => format!(
                    "Dominant hand    {}",
                    if self.hand == Hand::Right {
                        "right"
                    } else {
                        "left"
                    }
                ),
                Item::Invert => format!(
                    "Side inverted    {}",
                    if self.invert_side_axis {
                        "yes (study)"
                    } else {
                        "no"
                    }
                ),
                Item::DeadZone => format!("Dead zone        {:.2}", self.dead_zone),
                Item::Condition => format!("Condition        {}", self.condition.label()),
                Item::Variant => format!("Variant          {}", self.variant.label()),
                Item::Allocation => format!("Allocation       {}", self.rule.display()),
                Item::Timing => format!(
                    "Timing           {}",
                    if self.timing == Timing::Study {
                        "study (10 ticks/s)"
                    } else {
                        "real time (50 ticks/s)"
                    }
                ),
                Item::FreePlay => "Start free play".into(),
                Item::Protocol => "Run protocol".into(),
                Item::Quit => "Quit".into(),
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The menu line of `item`.
    fn at(item: Item) -> usize {
        ITEMS.iter().position(|i| *i == item).unwrap()
    }

    fn all(_: &str, _: Condition) -> bool {
        true
    }

    #[test]
    fn navigation_changes_values_and_starts() {
        let mut m = MenuModel::default();
        assert_eq!(m.item(), Item::Participant);
        m.apply(MenuAction::Select(4), &all);
        assert_eq!(m.item(), Item::Condition);
        m.apply(MenuAction::Right, &all);
        m.apply(MenuAction::Right, &all);
        assert_eq!(m.condition, Condition::General);
        m.apply(MenuAction::Left, &all);
        assert_eq!(m.condition, Condition::Individual);
        m.apply(MenuAction::Up, &all);
        m.apply(MenuAction::Activate, &all);
        assert_eq!(m.dead_zone, 0.10);
        m.cursor = 0;
        m.apply(MenuAction::Up, &all);
        assert_eq!(m.item(), Item::Quit);
        assert_eq!(m.apply(MenuAction::Activate, &all), Some(MenuEvent::Quit));
        m.apply(MenuAction::Select(at(Item::FreePlay)), &all);
        assert_eq!(
            m.apply(MenuAction::Activate, &all),
            Some(MenuEvent::Start(Mode::FreePlay))
        );
    }

    #[test]
    fn bad_ids_and_missing_models_are_refused_with_a_line() {
        let mut m = MenuModel {
            cursor: 0,
            ..MenuModel::default()
        };
        for _ in 0..3 {
            m.apply(MenuAction::Backspace, &all);
        }
        assert_eq!(m.participant, "");
        m.cursor = at(Item::FreePlay);
        assert_eq!(m.apply(MenuAction::Activate, &all), None);
        assert_eq!(m.message.as_deref(), Some("enter a participant ID first"));
        for id in ["../x", "a b", "-x", "é"] {
            assert!(check_participant_id(id).is_err(), "{id}");
        }
        assert!(check_participant_id("P07_b-2").is_ok());
        m.participant = "P07".into();
        m.condition = Condition::Individual;
        let none = |_: &str, c: Condition| c != Condition::Individual;
        assert_eq!(m.apply(MenuAction::Activate, &none), None);
        assert!(
            m.message
                .as_deref()
                .unwrap()
                .contains("Individual Koopman needs a model"),
            "{:?}",
            m.message
        );
        // The protocol makes the model itself: it starts.
        m.cursor = at(Item::Protocol);
        assert_eq!(
            m.apply(MenuAction::Activate, &none),
            Some(MenuEvent::Start(Mode::Protocol))
        );
    }

    #[test]
    fn a_pad_alone_can_pick_an_id() {
        let mut m = MenuModel {
            cursor: 0,
            ..MenuModel::default()
        };
        m.apply(MenuAction::Right, &all);
        assert_eq!(m.participant, "P02");
        m.participant = "x".into();
        m.apply(MenuAction::Right, &all);
        assert_eq!(m.participant, "x01");
        m.participant.clear();
        m.apply(MenuAction::Right, &all);
        assert_eq!(m.participant, "P01");
        m.apply(MenuAction::Type('7'), &all);
        assert_eq!(m.participant, "P017");
    }

    #[test]
    fn a_long_id_is_refused_not_cut() {
        let mut m = MenuModel {
            participant: String::new(),
            ..MenuModel::default()
        };
        let id = "lab-2026-december-session-P07-afternoon-xy";
        assert_eq!(id.len(), 42);
        for c in id.chars() {
            m.apply(MenuAction::Type(c), &all);
        }
        assert_eq!(m.participant, id, "every character is kept");
        assert!(
            m.message
                .as_deref()
                .unwrap()
                .contains("at most 24 characters; this one has 42")
        );
        m.cursor = at(Item::Protocol);
        assert_eq!(m.apply(MenuAction::Activate, &all), None, "refused");
    }
}
