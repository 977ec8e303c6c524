//! The experimental conditions of SPEC section 8, one plugin each.
//!
//! Exactly one condition is active ([`ActiveCondition`]). When it or the variant changes, the
//! active condition's plugin installs its autonomy in the tick's first set, so a switch takes
//! effect on the next tick without a restart. User Only removes the autonomy; Individual,
//! General and Expert (one plugin, [`offline`]) plan on a model from the
//! [`library::ModelLibrary`]; Online starts from the paper's naive model and learns from
//! admitted ticks.

pub mod library;
pub(crate) mod offline;
pub mod online;
pub(crate) mod user_only;

use crate::autonomy::planner::Planner;
use crate::autonomy::planning::ActivePlanner;
use crate::config::SceneConfig;
use crate::state::ActiveVariant;
use bevy::ecs::change_detection::Tick;
use bevy::prelude::*;
use library::ModelLibrary;

use crate::config::protocol::Condition;
use crate::state::ActiveCondition;

/// What the condition plugins installed on a lander, and why not when they could not.
#[derive(Component, Debug, Clone, Default, PartialEq)]
pub struct ConditionStatus {
    pub installed: Option<(Condition, crate::config::Variant)>,
    /// Why the active condition runs without autonomy (its model is missing or unusable).
    pub error: Option<String>,
}

/// The five condition plugins.
pub struct ConditionPlugins;

impl Plugin for ConditionPlugins {
    fn build(&self, app: &mut App) {
        // What a lander needs from the conditions: what is installed, and when last.
        app.register_required_components::<crate::lander::Lander, ConditionStatus>()
            .register_required_components::<crate::lander::Lander, InstallStamp>();
        app.add_plugins((
            user_only::UserOnlyPlugin,
            offline::OfflineKoopmanPlugin,
            online::OnlineKoopmanPlugin,
        ));
    }
}

/// When a lander's active condition, variant and library last changed, as the installer that
/// ran last saw them.
///
/// An installer runs for a lander when one of them has changed since. The stamp is kept by the
/// installers themselves, so a switch made while the tick is paused (the menu, a phase's
/// notice, a break between trials) is seen on the next tick that runs, and the next condition
/// never flies without its autonomy. The tick runs only while the game's screen is play.
#[derive(Component, Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct InstallStamp(Option<[Tick; 3]>);

/// What an installer reads and writes of each lander.
pub(crate) type Installing<'a> = (
    Entity,
    Ref<'a, ActiveCondition>,
    Ref<'a, ActiveVariant>,
    Ref<'a, ModelLibrary>,
    &'a mut InstallStamp,
    &'a mut ActivePlanner,
    &'a mut ConditionStatus,
);

/// Runs `install` for each lander where one of `conditions` is active and it, the variant or
/// the library changed since an installer last ran for it ([`InstallStamp`]), then stamps it.
pub(crate) fn each_due(
    landers: &mut Query<Installing>,
    conditions: &[Condition],
    mut install: impl FnMut(
        Entity,
        Condition,
        crate::config::Variant,
        &ModelLibrary,
    ) -> (Option<Planner>, ConditionStatus),
) {
    for (e, active, variant, library, mut done, mut planner, mut status) in landers.iter_mut() {
        let stamp = [
            active.last_changed(),
            variant.last_changed(),
            library.last_changed(),
        ];
        if !conditions.contains(&active.0) || done.0 == Some(stamp) {
            continue;
        }
        let (p, s) = install(e, active.0, variant.0, &library);
        planner.0 = p;
        *status = s;
        done.0 = Some(stamp);
    }
}

/// Adds the installer `system` to the tick's `Condition` set.
fn add_installer<M>(
    app: &mut App,
    set: crate::schedule::ConditionSet,
    system: impl IntoScheduleConfigs<bevy::ecs::system::ScheduleSystem, M>,
) {
    app.add_systems(FixedUpdate, system.in_set(set));
}

/// A planner for `variant` on `model` with the scene's settings.
pub(crate) fn planner_on(
    scene: &SceneConfig,
    variant: crate::config::Variant,
    model: &crate::learning::koopman::Koopman,
    handover: Option<&crate::learning::koopman::Koopman>,
) -> Planner {
    Planner::new(&scene.autonomy, variant, scene.physics.dt, model, handover)
}
