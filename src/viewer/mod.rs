//! The window (feature `viewer`): [`SwarmViewerPlugin`] draws whatever swarms the
//! [`SwarmPlugins`](crate::plugin::SwarmPlugins) runs in an app, and [`view_app`]
//! builds the app behind `fuzzy-swarm view SCENE`.
//!
//! What it draws: the field ([`ViewerField`]) and its walls, obstacles, robots as discs of
//! their real radius in their swarm's colour ([`SwarmColor`](crate::plugin::SwarmColor), or
//! the palette), goals as stars, each swarm's centroid and its radius `R` (eq. 12) as a ring,
//! fading trails, per-robot force vectors (internal, goal, swarm), a flash where a true
//! contact starts, and a HUD (simulated time, steps per second, contacts by kind, arrivals).
//!
//! In space (`bevy_fuzzy_swarm3d`, its `viewer` feature) the same viewer draws in 3-D:
//! robots as balls (unlit, in their swarm's colour), the field's box as its floor, walls as
//! wire frames, obstacles (balls, boxes, cylinders) lit by a sun and an ambient light, goal stars level
//! with their goals, the overlay's spheres and trails in space, seen by a perspective camera
//! that orbits the field's middle (`ViewerOrbit`, `+z` up).
//!
//! The overlay (rings, goals, routes, forces, contact flashes) is [`SwarmDebugPlugin`]'s,
//! in its gizmo group [`SwarmGizmos`](crate::debug::SwarmGizmos); the viewer adds the filled
//! discs, the field, the trails, the HUD, the camera and the controls.
//!
//! # Controls
//!
//! The default bindings ([`ViewerControls`], a resource: rebind or unbind any of them, or start
//! with [`ViewerControls::none`]):
//!
//! | Key / mouse | Does |
//! |---|---|
//! | Space | pause / resume |
//! | → | one physics step (also while paused) |
//! | + / − | simulation speed × 2 / ÷ 2 (1/16× to 64×) |
//! | R | restart the scene (with [`SwarmLiveScenePlugin`](crate::scene::SwarmLiveScenePlugin)) |
//! | drag (left button) | pan (in space: orbit the focus; with Shift: move it) |
//! | wheel | zoom about the cursor (in space: nearer to or farther from the focus) |
//! | F | force vectors on / off |
//! | H | this help |
//!
//! Pause, step and speed act on `Time<Virtual>` and `Time<Fixed>`: they govern physics that
//! runs in `FixedUpdate` (as [`SwarmLiveScenePlugin`](crate::scene::SwarmLiveScenePlugin) runs it, or
//! `RapierPhysicsPlugin::in_fixed_schedule()` with `SwarmPlugins::in_fixed_schedule()`).
//!
//! ```no_run
//! use bevy::prelude::*;
//! use bevy_fuzzy_swarm::prelude::*;
//! use bevy_fuzzy_swarm::viewer::SwarmViewerPlugin;
//! use bevy_rapier2d::prelude::*;
//!
//! App::new()
//!     .add_plugins(DefaultPlugins)
//!     .add_plugins(RapierPhysicsPlugin::<NoUserData>::default().in_fixed_schedule())
//!     .add_plugins(SwarmPlugins::default().in_fixed_schedule())
//!     .add_plugins(SwarmViewerPlugin::default())
//!     .add_systems(Startup, |mut commands: Commands| {
//!         commands.spawn_swarm(SwarmSpec::new("red", Vec2::new(400.0, 0.0)).with_positions([
//!             Vec2::ZERO,
//!             Vec2::new(40.0, 0.0),
//!         ]));
//!     })
//!     .run();
//! ```

mod app;
mod controls;
mod hud;
#[cfg(feature = "dim3")]
mod orbit;
mod overlays;
#[cfg(not(feature = "dim3"))]
mod pan;
mod visuals;

use bevy::prelude::*;

use crate::debug::{SwarmDebugPlugin, SwarmDebugSettings, SwarmDebugSystems};

pub use app::{ViewOptions, view_app};
pub use controls::{ViewerCamera, ViewerControls};
#[cfg(feature = "dim3")]
pub use orbit::ViewerOrbit;
pub use visuals::ViewerField;

/// Draws the swarms of the app it is added to (see the [module docs](self)).
#[derive(Debug, Clone)]
pub struct SwarmViewerPlugin {
    /// Spawn a camera ([`ViewerCamera`]) framing the field (in space a `Camera3d` with a
    /// `ViewerOrbit`, and a sun and ambient light); off when the app has its own.
    pub spawn_camera: bool,
    /// The settings the viewer starts with.
    pub settings: ViewerSettings,
    /// What the gizmo overlay draws at the start: the viewer adds [`SwarmDebugPlugin`] with
    /// these (robot and obstacle outlines off: the viewer fills them), unless the app has
    /// added it.
    pub overlay: SwarmDebugSettings,
    /// The key and mouse bindings ([`ViewerControls::none`]: the viewer reads no input and
    /// leaves `Time<Virtual>` alone).
    pub controls: ViewerControls,
    /// The window's clear colour the viewer sets (`None`: the app's own stays).
    pub clear_color: Option<Color>,
}

impl Default for SwarmViewerPlugin {
    fn default() -> Self {
        Self {
            spawn_camera: true,
            settings: ViewerSettings::default(),
            overlay: SwarmDebugSettings { robots: false, obstacles: false, ..default() },
            controls: ViewerControls::default(),
            clear_color: Some(visuals::BACKDROP),
        }
    }
}

/// What the viewer shows besides the overlay ([`SwarmDebugSettings`]); change it at run time
/// (H toggles the help).
#[derive(Resource, Reflect, Debug, Clone, PartialEq)]
#[reflect(Resource)]
pub struct ViewerSettings {
    /// Show the help overlay.
    pub show_help: bool,
    /// Trail points kept per robot (0: no trails).
    pub trail_points: usize,
    /// Physics steps between trail points.
    pub trail_every: u64,
}

impl Default for ViewerSettings {
    fn default() -> Self {
        Self { show_help: false, trail_points: 50, trail_every: 5 }
    }
}

/// The viewer's sets, in `Update`: input first, then what is drawn.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ViewerSystems {
    /// Keys and mouse.
    Input,
    /// Meshes, gizmos and the HUD.
    Draw,
}

impl Plugin for SwarmViewerPlugin {
    fn build(&self, app: &mut App) {
        if !app.is_plugin_added::<SwarmDebugPlugin>() {
            app.add_plugins(SwarmDebugPlugin { settings: self.overlay.clone() });
        }
        if let Some(color) = self.clear_color {
            app.insert_resource(ClearColor(color));
        }
        app.insert_resource(self.settings.clone())
            .insert_resource(self.controls.clone())
            .register_type::<ViewerSettings>()
            .register_type::<ViewerControls>()
            .configure_sets(
                Update,
                (ViewerSystems::Input, SwarmDebugSystems, ViewerSystems::Draw).chain(),
            )
            .add_plugins((
                visuals::plugin,
                overlays::plugin,
                hud::plugin,
                controls::plugin(self.spawn_camera),
            ));
    }
}
