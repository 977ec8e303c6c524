//! The window's frame: three cameras (a backdrop that clears the whole window, the world in its
//! viewport, the UI on top) and the two side panels, laid out by [`super::layout`] again
//! whenever the window's size changes.

use super::layout::layout;
use crate::state::Scene;
use bevy::camera::{ClearColorConfig, ScalingMode, Viewport, visibility::RenderLayers};
use bevy::prelude::*;
use bevy::window::{PrimaryWindow, WindowResized};

/// Space around the world, metres: the lander starts at the world's top edge, so its whole hull
/// shows above it.
pub(crate) const WORLD_MARGIN: f32 = 1.2;
/// The backdrop's colour (outside the world's viewport) and the panels'.
pub(crate) const BACKDROP: Color = Color::srgb(0.015, 0.017, 0.03);
pub(crate) const PANEL_BG: Color = Color::srgba(0.05, 0.06, 0.10, 1.0);
/// The colour of space inside the world's viewport.
pub(crate) const SPACE: Color = Color::srgb(0.01, 0.012, 0.03);
/// Render layers nothing is drawn on: the backdrop and UI cameras draw no meshes or gizmos.
const NOTHING: usize = 31;

/// The camera that draws the world (meshes, gizmos) in the middle of the window.
#[derive(Component)]
pub(crate) struct WorldCamera;

/// That a layout is in force (the first frame lays the window out even without a resize).
#[derive(Resource, Debug, Clone, Copy)]
pub(crate) struct CurrentLayout;

/// Which panel a UI root fills.
#[derive(Component, Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Panel {
    Left,
    Right,
    /// The world's rectangle (for the outcome banner, drawn over the sky).
    World,
}

/// Text whose size follows the layout: `scale` times the panels' base font.
#[derive(Component, Debug, Clone, Copy)]
pub(crate) struct PanelFont(pub(crate) f32);

pub(crate) struct FramePlugin;

impl Plugin for FramePlugin {
    fn build(&self, app: &mut App) {
        app.insert_resource(ClearColor(BACKDROP))
            .add_systems(PreStartup, spawn_cameras_and_panels)
            .add_systems(
                Update,
                participant_panels
                    .run_if(resource_exists::<crate::session::ParticipantPage>)
                    .in_set(crate::schedule::FrameSet::View),
            )
            .add_systems(
                PostUpdate,
                apply_layout.before(bevy::ui::UiSystems::Prepare),
            );
    }
}

/// The world's extent with its margin, metres, and that box's width / height.
pub(crate) fn world_box(scene: &Scene) -> (f32, f32) {
    (
        scene.world.width as f32 + 2.0 * WORLD_MARGIN,
        scene.world.height as f32 + 2.0 * WORLD_MARGIN,
    )
}

fn spawn_cameras_and_panels(mut commands: Commands, scene: Res<Scene>) {
    let (bw, bh) = world_box(&scene);
    commands.spawn((
        Name::new("Backdrop camera"),
        Camera2d,
        Camera {
            order: -1,
            ..default()
        },
        RenderLayers::layer(NOTHING),
        Msaa::Off,
    ));
    commands.spawn((
        Name::new("World camera"),
        WorldCamera,
        Msaa::Off,
        Camera2d,
        Camera {
            order: 0,
            clear_color: ClearColorConfig::Custom(SPACE),
            ..default()
        },
        Projection::from(OrthographicProjection {
            scaling_mode: ScalingMode::AutoMin {
                min_width: bw,
                min_height: bh,
            },
            ..OrthographicProjection::default_2d()
        }),
        Transform::from_xyz(
            scene.world.width as f32 / 2.0,
            scene.world.height as f32 / 2.0,
            0.0,
        ),
    ));
    commands.spawn((
        Name::new("Panels camera"),
        Camera2d,
        Camera {
            order: 1,
            clear_color: ClearColorConfig::None,
            ..default()
        },
        RenderLayers::layer(NOTHING),
        IsDefaultUiCamera,
        Msaa::Off,
    ));
    for panel in [Panel::Left, Panel::Right, Panel::World] {
        let bg = if panel == Panel::World {
            Color::NONE
        } else {
            PANEL_BG
        };
        commands.spawn((
            Name::new(format!("{panel:?} panel")),
            panel,
            Node {
                position_type: PositionType::Absolute,
                flex_direction: FlexDirection::Column,
                padding: UiRect::all(px(10)),
                row_gap: px(4),
                overflow: Overflow::clip(),
                border_radius: BorderRadius::all(px(6)),
                ..default()
            },
            BackgroundColor(bg),
        ));
    }
}

/// A participant's page: the HUD panel only in flight (and paused), the experimenter's panel
/// never, so the notices and the end stand alone on the world.
fn participant_panels(
    screen: Res<State<crate::session::Screen>>,
    mut panels: Query<(&Panel, &mut Visibility)>,
) {
    use crate::session::Screen;
    let flying = matches!(*screen.get(), Screen::Playing | Screen::Paused);
    for (p, mut v) in &mut panels {
        let shown = match p {
            Panel::Left => flying,
            Panel::Right => false,
            Panel::World => true,
        };
        v.set_if_neq(if shown {
            Visibility::Inherited
        } else {
            Visibility::Hidden
        });
    }
}

/// Lays the window out again when its size changes (and on the first frame).
#[allow(clippy::type_complexity, clippy::too_many_arguments)]
fn apply_layout(
    mut resized: MessageReader<WindowResized>,
    window: Query<&Window, With<PrimaryWindow>>,
    scene: Res<Scene>,
    current: Option<Res<CurrentLayout>>,
    mut commands: Commands,
    mut camera: Query<&mut Camera, With<WorldCamera>>,
    mut panels: Query<(&Panel, &mut Node)>,
    mut fonts: Query<(&PanelFont, &mut TextFont)>,
    added: Query<(), Added<PanelFont>>,
) {
    let changed = resized.read().count() > 0 || current.is_none();
    if !changed && added.is_empty() {
        return;
    }
    let Ok(win) = window.single() else {
        return;
    };
    let (bw, bh) = world_box(&scene);
    let l = layout(win.width(), win.height(), bw / bh);
    if changed {
        let sf = win.scale_factor();
        if let Ok(mut cam) = camera.single_mut() {
            cam.viewport = Some(Viewport {
                physical_position: UVec2::new((l.world.x * sf) as u32, (l.world.y * sf) as u32),
                physical_size: UVec2::new(
                    ((l.world.w * sf) as u32).max(1),
                    ((l.world.h * sf) as u32).max(1),
                ),
                ..default()
            });
        }
        for (p, mut node) in &mut panels {
            let a = match p {
                Panel::Left => l.left,
                Panel::Right => l.right,
                Panel::World => l.world,
            };
            node.left = px(a.x);
            node.top = px(a.y);
            node.width = px(a.w);
            node.height = px(a.h);
        }
        commands.insert_resource(CurrentLayout);
    }
    for (f, mut font) in &mut fonts {
        let want = FontSize::Px(l.font * f.0);
        if font.font_size != want {
            font.font_size = want;
        }
    }
}
