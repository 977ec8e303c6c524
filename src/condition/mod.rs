//! The experimental conditions of SPEC section 8, one plugin each.
//!
//! Exactly one condition is active ([`ActiveCondition`]). When it or the variant changes, the
//! active condition's plugin installs its autonomy in the tick's first set, so a switch takes
//! effect on the next tick without a restart. User Only removes the autonomy; Individual,
//! General and Expert plan on a model from the [`library::ModelLibrary`]; Online starts from the
//! paper's naive model and learns from admitted ticks.

pub mod expert;
pub mod general;
pub mod individual;
pub mod library;
pub mod online;
pub mod user_only;

use crate::autonomy::planner::Planner;
use crate::autonomy::plugin::ActivePlanner;
use crate::schedule::TickSet;
use crate::state::ActiveVariant;
use crate::state::Scene;
use bevy::prelude::*;
use library::ModelLibrary;

pub use crate::config::protocol::Condition;
use crate::state::ActiveCondition;

/// What the condition plugins installed, and why not when they could not.
#[derive(Resource, Debug, Clone, Default, PartialEq)]
pub struct ConditionStatus {
    pub installed: Option<(Condition, crate::autonomy::planner::Variant)>,
    /// Why the active condition runs without autonomy (its model is missing or unusable).
    pub error: Option<String>,
}

/// The five condition plugins and the resources they share.
pub struct ConditionPlugins;

impl Plugin for ConditionPlugins {
    fn build(&self, app: &mut App) {
        app.init_resource::<ActiveCondition>()
            .init_resource::<ConditionStatus>()
            .init_resource::<ModelLibrary>()
            .add_plugins((
                user_only::UserOnlyPlugin,
                individual::IndividualKoopmanPlugin,
                general::GeneralKoopmanPlugin,
                expert::ExpertKoopmanPlugin,
                online::OnlineKoopmanPlugin,
            ));
    }
}

/// Run condition: `condition` is active and it, the variant or the library just changed.
pub fn switched_to(
    condition: Condition,
) -> impl Fn(Res<ActiveCondition>, Res<ActiveVariant>, Res<ModelLibrary>) -> bool + Clone {
    move |active: Res<ActiveCondition>, variant: Res<ActiveVariant>, library: Res<ModelLibrary>| {
        active.0 == condition
            && (active.is_changed() || variant.is_changed() || library.is_changed())
    }
}

/// Adds `condition`'s installer to the tick's `Condition` set.
fn add_installer<M>(
    app: &mut App,
    condition: Condition,
    system: impl IntoScheduleConfigs<bevy::ecs::system::ScheduleSystem, M>,
) {
    app.add_systems(
        FixedUpdate,
        system
            .in_set(TickSet::Condition)
            .run_if(switched_to(condition)),
    );
}

/// The installer of the offline conditions (Individual, General, Expert): a planner on the
/// library's model for `condition`, or no autonomy and a reason.
#[allow(clippy::type_complexity)]
fn install_offline(
    condition: Condition,
) -> impl FnMut(
    Res<Scene>,
    Res<ModelLibrary>,
    Res<ActiveVariant>,
    ResMut<ActivePlanner>,
    ResMut<ConditionStatus>,
) {
    move |scene, library, variant, mut planner, mut status| {
        let v = variant.0;
        match library.planner_for(condition, v, &scene) {
            Ok(p) => {
                planner.0 = Some(p);
                *status = ConditionStatus {
                    installed: Some((condition, v)),
                    error: None,
                };
            }
            Err(e) => {
                warn!("{e}");
                planner.0 = None;
                *status = ConditionStatus {
                    installed: None,
                    error: Some(e),
                };
            }
        }
    }
}

/// A planner for `variant` on `model` with the scene's settings.
pub fn planner_on(
    scene: &Scene,
    variant: crate::autonomy::planner::Variant,
    model: &crate::learning::koopman::Koopman,
    handover: Option<&crate::learning::koopman::Koopman>,
) -> Planner {
    Planner::new(&scene.autonomy, variant, scene.physics.dt, model, handover)
}
