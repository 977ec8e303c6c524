//! `mbsc play --screenshot FILE.png`: run a few frames, save the window, exit.

use bevy::prelude::*;
use bevy::render::view::screenshot::{Screenshot, save_to_disk};
use std::path::PathBuf;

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
        .add_systems(Update, take);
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
