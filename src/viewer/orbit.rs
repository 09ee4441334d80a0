//! The camera in space: it orbits a focus point (drag the pan button), moves the focus
//! (Shift + drag) and zooms (the wheel), framed at the start on the field's box, or on the
//! robots and goals it first sees. `+z` is up.

use bevy::core_pipeline::tonemapping::Tonemapping;
use bevy::input::mouse::{AccumulatedMouseMotion, AccumulatedMouseScroll, MouseScrollUnit};
use bevy::prelude::*;
use bevy::window::PrimaryWindow;

use super::ViewerCamera;
use super::controls::{FramedRobots, ViewerControls, framed_box};
use super::visuals::ViewerField;
use crate::plugin::Swarm;

/// Where the viewer's camera in space looks from: a point on a sphere about `focus`.
#[derive(Component, Debug, Clone, Copy, PartialEq, Reflect)]
#[reflect(Component)]
pub struct ViewerOrbit {
    /// The point looked at.
    pub focus: Vec3,
    /// The camera's bearing from the focus, radians from `+x` towards `+y`.
    pub yaw: f32,
    /// Its elevation above the focus's horizontal plane, radians (below ±1.5).
    pub pitch: f32,
    /// Its distance from the focus.
    pub distance: f32,
}

impl Default for ViewerOrbit {
    /// From the south-west, 30° up.
    fn default() -> Self {
        Self { focus: Vec3::ZERO, yaw: -2.2, pitch: 0.52, distance: 1000.0 }
    }
}

impl ViewerOrbit {
    /// The camera's transform: at the orbit's point, looking at the focus, `+z` up.
    pub fn transform(&self) -> Transform {
        let (sin_pitch, cos_pitch) = self.pitch.sin_cos();
        let (sin_yaw, cos_yaw) = self.yaw.sin_cos();
        let from = Vec3::new(cos_pitch * cos_yaw, cos_pitch * sin_yaw, sin_pitch);
        Transform::from_translation(self.focus + from * self.distance)
            .looking_at(self.focus, Vec3::Z)
    }
}

/// The camera, and the light the scene is seen by: the sun from the south-west, high, and a
/// soft ambient.
pub(super) fn spawn_camera_and_light(mut commands: Commands) {
    commands.spawn((
        Camera3d::default(),
        // Colours as the swarms give them (a tone curve would shift them).
        Tonemapping::None,
        ViewerCamera::default(),
        ViewerOrbit::default(),
        Name::new("viewer camera"),
    ));
    commands.spawn((
        DirectionalLight { illuminance: 6_000.0, ..default() },
        Transform::from_xyz(-0.4, -0.6, 1.0).looking_at(Vec3::ZERO, Vec3::Z),
        Name::new("viewer sun"),
    ));
    commands.insert_resource(GlobalAmbientLight { brightness: 400.0, ..default() });
}

/// Radians of turn per pixel dragged.
const TURN_PER_PIXEL: f32 = 0.005;

/// Drag to orbit, Shift + drag to move the focus, the wheel to come nearer or go farther.
pub(super) fn orbit_and_zoom(
    controls: Res<ViewerControls>,
    buttons: Res<ButtonInput<MouseButton>>,
    keys: Res<ButtonInput<KeyCode>>,
    motion: Res<AccumulatedMouseMotion>,
    scroll: Res<AccumulatedMouseScroll>,
    mut camera: Query<(&mut ViewerOrbit, &Transform), With<ViewerCamera>>,
) {
    let Ok((mut orbit, transform)) = camera.single_mut() else { return };
    if controls.pan.is_some_and(|b| buttons.pressed(b)) && motion.delta != Vec2::ZERO {
        if keys.any_pressed([KeyCode::ShiftLeft, KeyCode::ShiftRight]) {
            // The focus follows the pointer in the view's plane.
            let scale = orbit.distance * 0.0015;
            let by =
                (-transform.right() * motion.delta.x + transform.up() * motion.delta.y) * scale;
            orbit.focus += by;
        } else {
            orbit.yaw -= motion.delta.x * TURN_PER_PIXEL;
            orbit.pitch = (orbit.pitch + motion.delta.y * TURN_PER_PIXEL).clamp(-1.5, 1.5);
        }
    }
    let lines = match scroll.unit {
        MouseScrollUnit::Line => scroll.delta.y,
        MouseScrollUnit::Pixel => scroll.delta.y / 40.0,
    };
    if controls.zoom && lines != 0.0 {
        orbit.distance = (orbit.distance * 0.85f32.powf(lines)).clamp(1.0, 1e6);
    }
}

/// Frames the field's box (or the robots and goals) once: the focus at its middle, the
/// distance at which its bounding sphere fills the view's height.
pub(super) fn frame_camera(
    field: Option<Res<ViewerField>>,
    mut camera: Query<(&mut ViewerCamera, &mut ViewerOrbit, &mut Projection)>,
    robots: FramedRobots,
    swarms: Query<&Swarm>,
    window: Query<&Window, With<PrimaryWindow>>,
) {
    let Ok((mut viewer, mut orbit, mut projection)) = camera.single_mut() else { return };
    if viewer.framed || window.is_empty() {
        return;
    }
    let Some((min, max)) = framed_box(field.as_deref(), &robots, &swarms) else { return };
    let Projection::Perspective(perspective) = projection.as_mut() else { return };
    let radius = ((max - min).length() / 2.0).max(1.0);
    orbit.focus = (min + max) / 2.0;
    orbit.distance = radius / (perspective.fov / 2.0).sin();
    perspective.near = (orbit.distance * 1e-3).max(0.1);
    perspective.far = orbit.distance * 10.0;
    viewer.framed = true;
}

/// The camera where its orbit puts it (and its far plane beyond the focus's far side).
pub(super) fn place_camera(
    mut camera: Query<(&ViewerOrbit, &mut Transform, &mut Projection), Changed<ViewerOrbit>>,
) {
    for (orbit, mut transform, mut projection) in &mut camera {
        *transform = orbit.transform();
        if let Projection::Perspective(perspective) = projection.as_mut() {
            perspective.far = perspective.far.max(orbit.distance * 3.0);
        }
    }
}
