//! Keys and the camera's controls: pause, step, speed, restart, toggles; the camera is
//! panned and zoomed in the plane (`pan`), orbited in space (`orbit`).

use bevy::prelude::*;

use super::visuals::ViewerField;
use super::{ViewerSettings, ViewerSystems};
use crate::debug::SwarmDebugSettings;
use crate::dim::{Vect, position};
use crate::plugin::{Robot, Swarm};
use crate::scene::{RestartScene, step_once};

/// The camera the viewer pans and zooms (spawned by the plugin unless told not to; put it on
/// your own `Camera2d` to have the viewer drive that one; in space, a `Camera3d` with a
/// `ViewerOrbit`).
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
    /// Drag with this button to pan (`None`: no panning); in space, to orbit the focus (with
    /// Shift held, to move it).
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
            #[cfg(not(feature = "dim3"))]
            let what = "pan";
            #[cfg(feature = "dim3")]
            let what = "orbit (Shift: move)";
            lines.push((format!("drag {button:?}").to_lowercase(), what));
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
        #[cfg(not(feature = "dim3"))]
        {
            use super::pan::{frame_camera, pan_and_zoom};
            if spawn_camera {
                app.add_systems(Startup, |mut commands: Commands| {
                    commands.spawn((Camera2d, ViewerCamera::default(), Name::new("viewer camera")));
                });
            }
            app.add_systems(
                Update,
                (keys, pan_and_zoom, frame_camera).chain().in_set(ViewerSystems::Input),
            );
        }
        #[cfg(feature = "dim3")]
        {
            use super::orbit::{
                frame_camera, orbit_and_zoom, place_camera, spawn_camera_and_light,
            };
            if spawn_camera {
                app.add_systems(Startup, spawn_camera_and_light);
            }
            app.register_type::<super::orbit::ViewerOrbit>().add_systems(
                Update,
                (keys, orbit_and_zoom, frame_camera, place_camera)
                    .chain()
                    .in_set(ViewerSystems::Input),
            );
        }
        app.add_message::<RestartScene>();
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

/// The robots a camera frames when the app has no [`ViewerField`].
pub(super) type FramedRobots<'w, 's> =
    Query<'w, 's, &'static Transform, (With<Robot>, Without<ViewerCamera>)>;

/// What the camera frames once: the field, or the box round the robots and goals it first
/// sees with 50 units to spare (`None` while there are none).
pub(super) fn framed_box(
    field: Option<&ViewerField>,
    robots: &FramedRobots,
    swarms: &Query<&Swarm>,
) -> Option<(Vect, Vect)> {
    if let Some(field) = field {
        return Some((field.min, field.max));
    }
    let points =
        robots.iter().map(|t| position(t.translation)).chain(swarms.iter().map(|s| s.goal));
    let (min, max) = points.fold(None, |acc: Option<(Vect, Vect)>, p| {
        Some(acc.map_or((p, p), |(lo, hi)| (lo.min(p), hi.max(p))))
    })?;
    Some((min - 50.0, max + 50.0))
}
