//! `mbsc play --screenshot FILE.png`: run a few frames, save the window, exit.

use crate::schedule::FrameSet;
use bevy::prelude::*;
use bevy::render::view::screenshot::{Screenshot, save_to_disk};
use std::path::PathBuf;

/// A screenshot is never written over an existing file (the plugin also knows the shot is saved
/// when the file appears).
pub fn refuse_existing(path: Option<&PathBuf>) -> Result<(), String> {
    match path.filter(|p| p.exists()) {
        Some(p) => Err(format!(
            "{} exists; the screenshot is never written over it (remove it or pick another name)",
            p.display()
        )),
        None => Ok(()),
    }
}

/// When asked, shoot `path` after `frames` frames, drawing every frame meanwhile (the menus
/// would otherwise rest).
pub fn shoot(app: &mut App, path: Option<&PathBuf>, frames: u32) {
    if let Some(path) = path {
        app.insert_resource(super::idle::KeepAwake);
        app.add_plugins(ScreenshotPlugin {
            path: path.clone(),
            frames,
        });
    }
}

/// Take one screenshot after `frames` frames, then exit once it is on disk.
pub struct ScreenshotPlugin {
    pub path: PathBuf,
    pub frames: u32,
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
/// free N): for the docs, a lab's notes, a bug report.
pub struct ScreenshotKeyPlugin;

impl Plugin for ScreenshotKeyPlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(Update, on_key.in_set(FrameSet::Capture));
    }
}

fn on_key(keys: Res<ButtonInput<KeyCode>>, mut commands: Commands) {
    if !keys.just_pressed(KeyCode::F12) {
        return;
    }
    let dir = PathBuf::from("screenshots");
    if let Err(e) = std::fs::create_dir_all(&dir) {
        warn!("no screenshot: cannot create {}: {e}", dir.display());
        return;
    }
    let Some(path) = (1..10_000)
        .map(|n| dir.join(format!("mbsc-{n}.png")))
        .find(|p| !p.exists())
    else {
        warn!("no screenshot: {} is full", dir.display());
        return;
    };
    info!("screenshot: {}", path.display());
    commands
        .spawn(Screenshot::primary_window())
        .observe(save_to_disk(path));
}
