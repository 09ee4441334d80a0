//! Keys, mouse and the camera: pause, step, speed, restart, toggles, pan and zoom.

use bevy::input::mouse::{AccumulatedMouseMotion, AccumulatedMouseScroll, MouseScrollUnit};
use bevy::prelude::*;
use bevy::window::PrimaryWindow;

use super::hud::HUD_WIDTH;
use super::visuals::ViewerField;
use super::{ViewerSettings, ViewerSystems};
use crate::debug::SwarmDebugSettings;
use crate::plugin::{Robot, Swarm};
use crate::scene::{RestartScene, step_once};

/// The camera the viewer pans and zooms (spawned by the plugin unless told not to; put it on
/// your own `Camera2d` to have the viewer drive that one).
#[derive(Component, Debug, Default)]
pub struct ViewerCamera {
    /// The camera has been fitted to the field (or the swarms) once.
    pub framed: bool,
}

/// The viewer's key and mouse bindings, a resource: rebind or unbind any action at run time.
/// Each action fires on any of its keys; an empty list leaves it unbound.
#[derive(Resource, Reflect, Debug, Clone, PartialEq)]
#[reflect(Resource, Default)]
pub struct ViewerControls {
    /// Pause / resume `Time<Virtual>`.
    pub pause: Vec<KeyCode>,
    /// One physics step (also while paused).
    pub step: Vec<KeyCode>,
    /// Simulation speed × 2 (up to 64×).
    pub faster: Vec<KeyCode>,
    /// Simulation speed ÷ 2 (down to 1/16×).
    pub slower: Vec<KeyCode>,
    /// Restart the scene ([`RestartScene`]).
    pub restart: Vec<KeyCode>,
    /// Force vectors on / off ([`SwarmDebugSettings::forces`]).
    pub toggle_forces: Vec<KeyCode>,
    /// The help overlay on / off.
    pub toggle_help: Vec<KeyCode>,
    /// Drag with this button to pan (`None`: no panning).
    pub pan: Option<MouseButton>,
    /// The wheel zooms about the cursor.
    pub zoom: bool,
}

impl Default for ViewerControls {
    /// Space, →, + / −, R, F, H; drag with the left button, wheel zoom.
    fn default() -> Self {
        Self {
            pause: vec![KeyCode::Space],
            step: vec![KeyCode::ArrowRight],
            faster: vec![KeyCode::Equal, KeyCode::NumpadAdd],
            slower: vec![KeyCode::Minus, KeyCode::NumpadSubtract],
            restart: vec![KeyCode::KeyR],
            toggle_forces: vec![KeyCode::KeyF],
            toggle_help: vec![KeyCode::KeyH],
            pan: Some(MouseButton::Left),
            zoom: true,
        }
    }
}

impl ViewerControls {
    /// No bindings: the viewer reads neither keys nor mouse, and leaves time alone.
    pub fn none() -> Self {
        Self {
            pause: Vec::new(),
            step: Vec::new(),
            faster: Vec::new(),
            slower: Vec::new(),
            restart: Vec::new(),
            toggle_forces: Vec::new(),
            toggle_help: Vec::new(),
            pan: None,
            zoom: false,
        }
    }

    /// The bound actions as the help overlay lists them: (keys, what it does). ASCII only:
    /// Bevy's default font has no arrows or minus signs.
    pub fn help(&self) -> Vec<(String, &'static str)> {
        let keys = |keys: &[KeyCode]| {
            let mut names: Vec<String> = keys.iter().map(|&k| key_name(k)).collect();
            names.dedup();
            names.join(" ")
        };
        let mut lines = Vec::new();
        for (bound, what) in [
            (&self.pause, "pause / resume"),
            (&self.step, "one physics step"),
            (&self.faster, "simulation speed x2"),
            (&self.slower, "simulation speed /2"),
            (&self.restart, "restart the scene"),
        ] {
            if !bound.is_empty() {
                lines.push((keys(bound), what));
            }
        }
        if let Some(button) = self.pan {
            lines.push((format!("drag {button:?}").to_lowercase(), "pan"));
        }
        if self.zoom {
            lines.push(("wheel".to_string(), "zoom"));
        }
        for (bound, what) in [
            (&self.toggle_forces, "force vectors (internal, goal, swarm)"),
            (&self.toggle_help, "this help"),
        ] {
            if !bound.is_empty() {
                lines.push((keys(bound), what));
            }
        }
        lines
    }
}

/// A key's name as printed on it, where that is short (`KeyR` → `R`, `Equal` → `+`).
fn key_name(key: KeyCode) -> String {
    let name = format!("{key:?}");
    match key {
        KeyCode::Equal | KeyCode::NumpadAdd => "+".to_string(),
        KeyCode::Minus | KeyCode::NumpadSubtract => "-".to_string(),
        _ => name
            .strip_prefix("Key")
            .or_else(|| name.strip_prefix("Arrow"))
            .or_else(|| name.strip_prefix("Digit"))
            .unwrap_or(&name)
            .to_string(),
    }
}

/// Slowest and fastest simulation speeds.
const SPEEDS: (f32, f32) = (1.0 / 16.0, 64.0);

pub(super) fn plugin(spawn_camera: bool) -> impl Fn(&mut App) {
    move |app: &mut App| {
        if spawn_camera {
            app.add_systems(Startup, |mut commands: Commands| {
                commands.spawn((Camera2d, ViewerCamera::default(), Name::new("viewer camera")));
            });
        }
        app.add_message::<RestartScene>().add_systems(
            Update,
            (keys, pan_and_zoom, frame_camera).chain().in_set(ViewerSystems::Input),
        );
    }
}

#[allow(clippy::too_many_arguments)]
fn keys(
    keys: Res<ButtonInput<KeyCode>>,
    controls: Res<ViewerControls>,
    mut virtual_time: ResMut<Time<Virtual>>,
    mut fixed: ResMut<Time<Fixed>>,
    mut settings: ResMut<ViewerSettings>,
    mut overlay: ResMut<SwarmDebugSettings>,
    mut restart: MessageWriter<RestartScene>,
) {
    let pressed = |bound: &[KeyCode]| keys.any_just_pressed(bound.iter().copied());
    if pressed(&controls.pause) {
        virtual_time.toggle();
    }
    if pressed(&controls.step) {
        step_once(&mut fixed);
    }
    let faster = pressed(&controls.faster);
    let slower = pressed(&controls.slower);
    if faster != slower {
        let factor = if faster { 2.0 } else { 0.5 };
        let speed = (virtual_time.relative_speed() * factor).clamp(SPEEDS.0, SPEEDS.1);
        virtual_time.set_relative_speed(speed);
    }
    if pressed(&controls.restart) {
        restart.write(RestartScene);
    }
    if pressed(&controls.toggle_forces) {
        overlay.forces = !overlay.forces;
    }
    if pressed(&controls.toggle_help) {
        settings.show_help = !settings.show_help;
    }
}

/// The world point under a window position, for a camera at `camera` with `scale`.
fn world_at(camera: Vec2, scale: f32, cursor: Vec2, window: Vec2) -> Vec2 {
    let offset = cursor - window / 2.0;
    camera + Vec2::new(offset.x, -offset.y) * scale
}

fn pan_and_zoom(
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
fn frame_camera(
    field: Option<Res<ViewerField>>,
    window: Query<&Window, With<PrimaryWindow>>,
    mut camera: Query<(&mut ViewerCamera, &mut Transform, &mut Projection)>,
    robots: Query<&Transform, (With<Robot>, Without<ViewerCamera>)>,
    swarms: Query<&Swarm>,
) {
    let Ok((mut viewer, mut transform, mut projection)) = camera.single_mut() else { return };
    let Ok(window) = window.single() else { return };
    if viewer.framed {
        return;
    }
    let (min, max) = match field {
        Some(field) => (field.min, field.max),
        None => {
            let points = robots
                .iter()
                .map(|t| t.translation.truncate())
                .chain(swarms.iter().map(|s| s.goal));
            let Some((min, max)) = points.fold(None, |acc: Option<(Vec2, Vec2)>, p| {
                Some(acc.map_or((p, p), |(lo, hi)| (lo.min(p), hi.max(p))))
            }) else {
                return;
            };
            (min - 50.0, max + 50.0)
        }
    };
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
