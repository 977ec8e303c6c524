//! `mbsc play --screenshot FILE.png`: run a few frames, save the window, exit.
use crate::error::{Error, Result};

use crate::schedule::FrameSet;
use bevy::prelude::*;
use bevy::render::view::screenshot::{Screenshot, save_to_disk};
use std::path::PathBuf;

/// A screenshot is never written over an existing file (the plugin also knows the shot is saved
/// when the file appears).
pub(crate) fn refuse_existing(path: Option<&PathBuf>) -> Result<()> {
    match path.filter(|p| p.exists()) {
        Some(p) => Err(Error::config(format!(
            "{} exists; the screenshot is never written over it (remove it or pick another name)",
            p.display()
        ))),
        None => Ok(()),
    }
}

/// When asked, shoot `path` after `frames` frames, drawing every frame meanwhile (the menus
/// would otherwise rest).
pub(crate) fn shoot(app: &mut App, path: Option<&PathBuf>, frames: u32) {
    if let Some(path) = path {
        app.insert_resource(super::idle::KeepAwake);
        app.add_plugins(ScreenshotPlugin {
            path: path.clone(),
            frames,
        });
    }
}

/// Take one screenshot after `frames` frames, then exit once it is on disk.
pub(crate) struct ScreenshotPlugin {
    pub(crate) path: PathBuf,
    pub(crate) frames: u32,
}

#[derive(Resource)]
struct Plan {
    path: PathBuf,
    frames: u32,
    seen: u32,
    requested: bool,
}

impl Plugin for ScreenshotPlugin {
    fn build(&self, app: &mut App) {
        app.insert_resource(Plan {
            path: self.path.clone(),
            frames: self.frames,
            seen: 0,
            requested: false,
        })
        .add_systems(Update, take.in_set(FrameSet::Capture));
    }
}

fn take(mut commands: Commands, mut plan: ResMut<Plan>, mut exit: MessageWriter<AppExit>) {
    plan.seen += 1;
    if !plan.requested && plan.seen >= plan.frames {
        plan.requested = true;
        commands
            .spawn(Screenshot::primary_window())
            .observe(save_to_disk(plan.path.clone()));
    } else if plan.requested && plan.path.exists() {
        exit.write(AppExit::Success);
    } else if plan.seen > plan.frames + 600 {
        error!("the screenshot was not saved after 600 more frames");
        exit.write(AppExit::error());
    }
}

/// F12 saves the window as it is to `screenshots/mbsc-N.png` in the working folder (the next
/// free N): for the docs, a lab's notes, a bug report. What became of it is said on screen, for
/// a few seconds, over the world's foot: saved, or why not.
pub(crate) struct ScreenshotKeyPlugin;

impl Plugin for ScreenshotKeyPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<Toast>()
            .add_systems(Startup, spawn_toast)
            .add_systems(
                Update,
                (on_key, show_toast).chain().in_set(FrameSet::Capture),
            );
    }
}

/// How long the line about a screenshot stays on screen, s.
const TOAST_SECONDS: f32 = 4.0;

/// The line about the last F12, and the shot waiting to reach the disk.
#[derive(Resource, Default)]
struct Toast {
    text: String,
    since: Option<f32>,
    pending: Option<PathBuf>,
}

#[derive(Component)]
struct ToastText;

fn spawn_toast(mut commands: Commands, panels: Query<(Entity, &super::frame::Panel)>) {
    let Some((world, _)) = panels
        .iter()
        .find(|(_, p)| **p == super::frame::Panel::World)
    else {
        return;
    };
    commands.entity(world).with_children(|c| {
        c.spawn((
            Name::new("Screenshot line"),
            ToastText,
            Text::new(""),
            TextFont::default(),
            super::frame::PanelFont(0.9),
            TextColor(Color::srgb(1.0, 0.85, 0.35)),
            Node {
                position_type: PositionType::Absolute,
                bottom: px(8),
                left: px(8),
                ..default()
            },
            Visibility::Hidden,
        ));
    });
}

/// The next free `screenshots/mbsc-N.png`, checked writable by creating it (and removing the
/// empty file again): a folder that cannot be written is said at once, not only in the log.
fn next_shot(dir: &std::path::Path) -> Result<PathBuf> {
    std::fs::create_dir_all(dir).map_err(Error::io("create", dir))?;
    let path = (1..10_000)
        .map(|n| dir.join(format!("mbsc-{n}.png")))
        .find(|p| !p.exists())
        .ok_or_else(|| Error::stopped(format!("{} is full", dir.display())))?;
    std::fs::File::create_new(&path).map_err(Error::io("write", &path))?;
    std::fs::remove_file(&path).map_err(Error::io("write", &path))?;
    Ok(path)
}

fn on_key(
    keys: Res<ButtonInput<KeyCode>>,
    time: Res<Time<Real>>,
    mut toast: ResMut<Toast>,
    mut commands: Commands,
) {
    if !keys.just_pressed(KeyCode::F12) {
        return;
    }
    toast.since = Some(time.elapsed_secs());
    match next_shot(&PathBuf::from("screenshots")) {
        Ok(path) => {
            info!("screenshot: {}", path.display());
            toast.text = format!("Saving a screenshot to {} ...", path.display());
            toast.pending = Some(path.clone());
            commands
                .spawn(Screenshot::primary_window())
                .observe(save_to_disk(path));
        }
        Err(e) => {
            warn!("no screenshot: {e}");
            toast.text = format!("No screenshot: {e}");
            toast.pending = None;
        }
    }
}

fn show_toast(
    time: Res<Time<Real>>,
    mut toast: ResMut<Toast>,
    mut line: Query<(&mut Text, &mut Visibility), With<ToastText>>,
) {
    let now = time.elapsed_secs();
    if let Some(p) = toast.pending.clone() {
        if p.exists() {
            toast.text = format!("Screenshot saved: {}", p.display());
            toast.pending = None;
            toast.since = Some(now);
        } else if toast.since.is_some_and(|s| now - s > TOAST_SECONDS) {
            toast.text = format!("The screenshot did not reach {} (see the log)", p.display());
            toast.pending = None;
            toast.since = Some(now);
        }
    }
    let on = toast.since.is_some_and(|s| now - s < TOAST_SECONDS);
    for (mut t, mut v) in &mut line {
        if t.0 != toast.text {
            t.0 = toast.text.clone();
        }
        v.set_if_neq(if on {
            Visibility::Inherited
        } else {
            Visibility::Hidden
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_folder_that_cannot_be_written_is_named() {
        let tmp = tempfile::tempdir().unwrap();
        let p = next_shot(&tmp.path().join("shots")).unwrap();
        assert!(p.ends_with("mbsc-1.png") && !p.exists());
        // A file where the folder should be.
        let blocked = tmp.path().join("file");
        std::fs::write(&blocked, "x").unwrap();
        let e = next_shot(&blocked).unwrap_err();
        assert!(e.to_string().contains("cannot create"), "{e}");
    }
}
