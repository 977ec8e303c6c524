//! The experimenter overlay (off by default; O or F1 toggles it): the human's input, the
//! autonomy's control and the applied control as gauges, MDA's admitted light per thruster, the
//! running agreement, and in Online the samples learned and the live one-step error.

use crate::allocation::AgreementCounters;
use crate::condition::online::OnlineLearner;
use crate::condition::{Condition, ConditionStatus};
use crate::session::play::PlayToggles;
use crate::state::ActiveCondition;
use crate::state::AppliedCommand;
use crate::state::AutonomyCommand;
use crate::state::PilotCommand;
use bevy::prelude::*;

#[derive(Component)]
struct OverlayText;

pub struct OverlayPlugin;

impl Plugin for OverlayPlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(Startup, spawn).add_systems(Update, update);
    }
}

fn spawn(mut commands: Commands) {
    commands.spawn((
        OverlayText,
        Text::new(""),
        TextFont {
            font_size: FontSize::Vh(2.4),
            ..default()
        },
        TextColor(Color::srgb(0.9, 0.92, 0.96)),
        Node {
            position_type: PositionType::Absolute,
            top: vh(12),
            right: vh(2),
            padding: UiRect::all(vh(1.2)),
            ..default()
        },
        BackgroundColor(Color::srgba(0.03, 0.04, 0.08, 0.85)),
        Visibility::Hidden,
        GlobalZIndex(5),
    ));
}

/// `[--------|###-----]` for a value in [-1, 1], 8 cells a side.
pub fn gauge(v: f64) -> String {
    let cells = 8i32;
    let k = (v.clamp(-1.0, 1.0) * f64::from(cells)).round() as i32;
    let mut s = String::from("[");
    for i in -cells..cells {
        let filled = if k >= 0 {
            i >= 0 && i < k
        } else {
            i < 0 && i >= k
        };
        s.push(if filled { '#' } else { '-' });
        if i == -1 {
            s.push('|');
        }
    }
    s.push(']');
    s
}

#[allow(clippy::too_many_arguments)]
fn update(
    toggles: Res<PlayToggles>,
    human: Res<PilotCommand>,
    autonomy: Res<AutonomyCommand>,
    applied: Res<AppliedCommand>,
    agreement: Res<AgreementCounters>,
    condition: Res<ActiveCondition>,
    status: Res<ConditionStatus>,
    online: Option<Res<OnlineLearner>>,
    mut q: Query<(&mut Text, &mut Visibility), With<OverlayText>>,
) {
    let Ok((mut text, mut vis)) = q.single_mut() else {
        return;
    };
    *vis = if toggles.overlay {
        Visibility::Visible
    } else {
        Visibility::Hidden
    };
    if !toggles.overlay {
        return;
    }
    let ua = autonomy.0;
    let light = |ok: bool| {
        if ua.is_none() {
            "  -   "
        } else if ok {
            "PASSED"
        } else {
            "BLOCKED"
        }
    };
    let mut s = format!(
        "EXPERIMENTER ({})\n            main                 side\n",
        condition.0.label()
    );
    s += &format!("human    {}  {}\n", gauge(human.u[0]), gauge(human.u[1]));
    match ua {
        Some(u) => s += &format!("autonomy {}  {}\n", gauge(u[0]), gauge(u[1])),
        None => s += "autonomy (none under User Only)\n",
    }
    s += &format!(
        "applied  {}  {}\n",
        gauge(applied.u[0]),
        gauge(applied.u[1])
    );
    s += &format!(
        "MDA      {:<21}{}\n",
        light(applied.admitted[0]),
        light(applied.admitted[1])
    );
    let a = agreement.trial;
    if a.ticks > 0 {
        let sh = a.share();
        s += &format!(
            "agreement this trial: main {:.0}%  side {:.0}%\n",
            100.0 * sh[0],
            100.0 * sh[1]
        );
    }
    if let Some(e) = &status.error {
        s += &format!("{e}\n");
    }
    if condition.0 == Condition::Online
        && let Some(l) = online
    {
        s += &format!(
            "online: {} samples learned; one-step error {}",
            l.updates,
            l.last_one_step_error
                .map_or("-".into(), |e| format!("{e:.2e} m"))
        );
    }
    text.0 = s;
}
