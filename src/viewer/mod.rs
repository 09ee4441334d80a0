//! The window (feature `viewer`): [`SwarmViewerPlugin`] draws whatever swarms the
//! [`FuzzySwarmPlugin`](crate::plugin::FuzzySwarmPlugin) runs in an app, and [`view_app`]
//! builds the app behind `fuzzy-swarm view SCENE`.
//!
//! What it draws: the field ([`ViewerField`]) and its walls, obstacles, robots as discs of
//! their real radius in their swarm's colour ([`SwarmColor`](crate::plugin::SwarmColor), or
//! the palette), goals as stars, each swarm's centroid and its radius `R` (eq. 12) as a ring,
//! fading trails, per-robot force vectors (internal, goal, swarm), a flash where a true
//! contact starts, and a HUD (simulated time, steps per second, contacts by kind, arrivals).
//!
//! # Controls
//!
//! | Key / mouse | Does |
//! |---|---|
//! | Space | pause / resume |
//! | → | one physics step (also while paused) |
//! | + / − | simulation speed × 2 / ÷ 2 (1/16× to 64×) |
//! | R | restart the scene (with [`LiveScenePlugin`](crate::scene::LiveScenePlugin)) |
//! | drag (left button) | pan |
//! | wheel | zoom about the cursor |
//! | F | force vectors on / off |
//! | H | this help |
//!
//! Pause, step and speed act on `Time<Virtual>` and `Time<Fixed>`: they govern physics that
//! runs in `FixedUpdate` (as [`LiveScenePlugin`](crate::scene::LiveScenePlugin) runs it, or
//! `RapierPhysicsPlugin::in_fixed_schedule()` with `FuzzySwarmPlugin::in_fixed_schedule()`).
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
//!     .add_plugins(FuzzySwarmPlugin::default().in_fixed_schedule())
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
mod overlays;
mod visuals;

use bevy::prelude::*;

pub use app::{ViewOptions, view_app};
pub use controls::ViewerCamera;
pub use visuals::ViewerField;

/// Draws the swarms of the app it is added to (see the [module docs](self)).
#[derive(Debug, Clone)]
pub struct SwarmViewerPlugin {
    /// Spawn a 2-D camera ([`ViewerCamera`]) framing the field; off when the app has its own.
    pub spawn_camera: bool,
    /// The settings the viewer starts with.
    pub settings: ViewerSettings,
}

impl Default for SwarmViewerPlugin {
    fn default() -> Self {
        Self { spawn_camera: true, settings: ViewerSettings::default() }
    }
}

/// What the viewer shows; change it at run time (F and H toggle two of them).
#[derive(Resource, Reflect, Debug, Clone, PartialEq)]
#[reflect(Resource)]
pub struct ViewerSettings {
    /// Draw each robot's internal, goal and swarm force as arrows.
    pub show_forces: bool,
    /// Arrow length per unit of force (the forces are velocities: seconds).
    pub force_scale: f32,
    /// Show the help overlay.
    pub show_help: bool,
    /// Trail points kept per robot (0: no trails).
    pub trail_points: usize,
    /// Physics steps between trail points.
    pub trail_every: u64,
    /// Seconds (real time) a contact flash lasts.
    pub flash_seconds: f32,
}

impl Default for ViewerSettings {
    fn default() -> Self {
        Self {
            show_forces: false,
            force_scale: 1.0,
            show_help: false,
            trail_points: 50,
            trail_every: 5,
            flash_seconds: 0.8,
        }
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
        app.insert_resource(self.settings.clone())
            .register_type::<ViewerSettings>()
            .insert_resource(ClearColor(visuals::BACKDROP))
            .configure_sets(Update, (ViewerSystems::Input, ViewerSystems::Draw).chain())
            .add_plugins((
                visuals::plugin,
                overlays::plugin,
                hud::plugin,
                controls::plugin(self.spawn_camera),
            ));
    }
}
