//! The camera in the plane: dragged to pan, the wheel zooming about the cursor, framed at the
//! start on the field (or the swarms) right of the HUD.

use bevy::input::mouse::{AccumulatedMouseMotion, AccumulatedMouseScroll, MouseScrollUnit};
use bevy::prelude::*;
use bevy::window::PrimaryWindow;

use super::ViewerCamera;
use super::controls::{FramedRobots, ViewerControls, framed_box};
use super::hud::HUD_WIDTH;
use super::visuals::ViewerField;
use crate::plugin::Swarm;

/// The world point under a window position, for a camera at `camera` with `scale`.
fn world_at(camera: Vec2, scale: f32, cursor: Vec2, window: Vec2) -> Vec2 {
    let offset = cursor - window / 2.0;
    camera + Vec2::new(offset.x, -offset.y) * scale
}

pub(super) fn pan_and_zoom(
    controls: Res<ViewerControls>,
    buttons: Res<ButtonInput<MouseButton>>,
    motion: Res<AccumulatedMouseMotion>,
    scroll: Res<AccumulatedMouseScroll>,
    window: Query<&Window, With<PrimaryWindow>>,
    mut camera: Query<(&mut Transform, &mut Projection), With<ViewerCamera>>,
) {
    let Ok((mut transform, mut projection)) = camera.single_mut() else { return };
    let Projection::Orthographic(ortho) = projection.as_mut() else { return };
    if controls.pan.is_some_and(|b| buttons.pressed(b)) && motion.delta != Vec2::ZERO {
        transform.translation.x -= motion.delta.x * ortho.scale;
        transform.translation.y += motion.delta.y * ortho.scale;
    }
    let lines = match scroll.unit {
        MouseScrollUnit::Line => scroll.delta.y,
        MouseScrollUnit::Pixel => scroll.delta.y / 40.0,
    };
    if controls.zoom && lines != 0.0 {
        let new_scale = (ortho.scale * 0.85f32.powf(lines)).clamp(1e-3, 1e3);
        // Keep the point under the cursor where it is.
        if let Ok(window) = window.single()
            && let Some(cursor) = window.cursor_position()
        {
            let size = window.size();
            let camera = transform.translation.truncate();
            let anchor = world_at(camera, ortho.scale, cursor, size);
            let moved = world_at(camera, new_scale, cursor, size);
            transform.translation += (anchor - moved).extend(0.0);
        }
        ortho.scale = new_scale;
    }
}

/// Fits the field (or, without a [`ViewerField`], the swarms and their goals) in the window
/// once, right of the HUD's column, with a margin.
pub(super) fn frame_camera(
    field: Option<Res<ViewerField>>,
    window: Query<&Window, With<PrimaryWindow>>,
    mut camera: Query<(&mut ViewerCamera, &mut Transform, &mut Projection)>,
    robots: FramedRobots,
    swarms: Query<&Swarm>,
) {
    let Ok((mut viewer, mut transform, mut projection)) = camera.single_mut() else { return };
    let Ok(window) = window.single() else { return };
    if viewer.framed {
        return;
    }
    let Some((min, max)) = framed_box(field.as_deref(), &robots, &swarms) else { return };
    let Projection::Orthographic(ortho) = projection.as_mut() else { return };
    let margin = 20.0;
    let size = (max - min).max(Vec2::ONE);
    let room = (window.size() - Vec2::new(HUD_WIDTH + 2.0 * margin, 2.0 * margin)).max(Vec2::ONE);
    ortho.scale = (size / room).max_element();
    // The room's middle is HUD_WIDTH / 2 right of the window's.
    let center = (min + max) / 2.0 - Vec2::new(HUD_WIDTH / 2.0 * ortho.scale, 0.0);
    transform.translation = center.extend(transform.translation.z);
    viewer.framed = true;
}
