//! A lander is an entity: its tick state ([`crate::state`]), pilot, planner, allocation counters,
//! trial state and log are components of one [`Lander`] entity, and every tick system runs
//! over all landers in one pass. The parts of its trial's world (terrain, floor, hull, legs) are
//! entities of their own, tied to it by [`OfLander`].
//!
//! The game flies one lander, the [`PrimaryLander`]; the screens, the HUD and the tests read
//! that one through [`get`] and [`get_mut`] (or a `Single` query).

use bevy::ecs::component::Mutable;
use bevy::prelude::*;

/// Marks a lander's entity.
#[derive(Component, Debug, Clone, Copy, Default)]
pub struct Lander;

/// The lander a part of a trial's world belongs to.
#[derive(Component, Debug, Clone, Copy, PartialEq, Eq)]
pub struct OfLander(pub Entity);

/// The App's first lander: the one the game flies and the screens show.
#[derive(Resource, Debug, Clone, Copy, PartialEq, Eq)]
pub struct PrimaryLander(pub Entity);

/// The primary lander's entity.
pub fn primary(world: &World) -> Entity {
    world.resource::<PrimaryLander>().0
}

/// The primary lander's `T`, when it has one.
pub fn try_get<T: Component>(world: &World) -> Option<&T> {
    world.get::<T>(primary(world))
}

/// The primary lander's `T` (every lander has its tick state from the start).
pub fn get<T: Component>(world: &World) -> &T {
    try_get(world).unwrap_or_else(|| panic!("the lander has no {}", std::any::type_name::<T>()))
}

/// The primary lander's `T`, to change.
pub fn get_mut<T: Component<Mutability = Mutable>>(world: &mut World) -> Mut<'_, T> {
    let e = primary(world);
    world
        .get_mut::<T>(e)
        .unwrap_or_else(|| panic!("the lander has no {}", std::any::type_name::<T>()))
}

/// Gives the primary lander `component` (replacing its `T`).
pub fn insert<T: Component>(world: &mut World, component: T) {
    let e = primary(world);
    world.entity_mut(e).insert(component);
}
