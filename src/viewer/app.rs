//! The app behind `fuzzy-swarm view`: a window, the scene played live, the viewer, and
//! optionally a screenshot once the run is done.

use std::path::{Path, PathBuf};

use bevy::prelude::*;
use bevy::render::view::screenshot::{Screenshot, ScreenshotCaptured};
use bevy::window::{PrimaryWindow, WindowResolution};
use serde::Serialize;

use super::visuals::{FIELD, OBSTACLE, WALL};
use super::{SwarmViewerPlugin, ViewerCamera, ViewerField};
use crate::debug::{SwarmColors, star_radius};
use crate::dim::{DIM, Vect, position, translation};
use crate::plugin::{Robot, Swarm, SwarmMembers, SwarmState};
use crate::scene::{LivePlayback, LiveScene, SwarmLiveScenePlugin, SwarmScene};

/// How `fuzzy-swarm view` starts.
#[derive(Debug, Clone)]
pub struct ViewOptions {
    /// Stop after this many physics steps instead of the scene's duration.
    pub steps: Option<u64>,
    /// Simulation speed (1: real time).
    pub speed: f32,
    /// Start paused.
    pub paused: bool,
    /// Start with force vectors shown.
    pub show_forces: bool,
    /// Window size in logical pixels.
    pub window: (u32, u32),
    /// Once the run is done, save a screenshot here (PNG), write `FILE.json` beside it
    /// (where each robot and goal is, in world and pixel coordinates) and exit.
    pub screenshot: Option<PathBuf>,
}

impl Default for ViewOptions {
    fn default() -> Self {
        Self {
            steps: None,
            speed: 1.0,
            paused: false,
            show_forces: false,
            window: (1280, 800),
            screenshot: None,
        }
    }
}

/// The windowed app: `DefaultPlugins` (the features `viewer` enables), the scene played by
/// [`SwarmLiveScenePlugin`] and drawn by [`SwarmViewerPlugin`]. Call `.run()` on it.
pub fn view_app(scene: SwarmScene, options: &ViewOptions) -> App {
    let mut app = App::new();
    let size = crate::dim::Vect::from(scene.world.size);
    let title = format!("fuzzy-swarm: {}", scene.name);
    let mut live = SwarmLiveScenePlugin::new(scene);
    if let Some(steps) = options.steps {
        live = live.with_steps(steps);
    }
    app.add_plugins(DefaultPlugins.set(WindowPlugin {
        primary_window: Some(Window {
            title,
            resolution: WindowResolution::new(options.window.0, options.window.1),
            ..default()
        }),
        ..default()
    }))
    .add_plugins(live)
    .add_plugins({
        let mut viewer = SwarmViewerPlugin::default();
        viewer.overlay.forces = options.show_forces;
        viewer
    })
    .insert_resource(ViewerField { min: crate::dim::Vect::ZERO, max: size });
    let mut time = Time::<Virtual>::default();
    time.set_relative_speed(options.speed);
    if options.paused {
        time.pause();
    }
    app.insert_resource(time);
    if let Some(path) = &options.screenshot {
        let path = path.clone();
        app.add_systems(Last, move |world: &mut World, mut waited: Local<Option<u32>>| {
            capture_when_done(world, &path, &mut waited);
        });
    }
    app
}

/// Frames to wait after the last step before the screenshot, so every mesh, gizmo and HUD
/// line of the final state has reached the screen.
const SETTLE_FRAMES: u32 = 8;

fn capture_when_done(world: &mut World, path: &Path, waited: &mut Option<u32>) {
    let live = world.resource::<LiveScene>();
    if live.playback(world) != LivePlayback::Finished {
        return;
    }
    let frames = waited.get_or_insert(0);
    *frames += 1;
    if *frames != SETTLE_FRAMES {
        return;
    }
    let info = screenshot_info(world);
    let png = path.to_owned();
    world.spawn(Screenshot::primary_window()).observe(
        move |captured: On<ScreenshotCaptured>, mut exit: MessageWriter<AppExit>| match save(
            &captured.image,
            &png,
            &info,
        ) {
            Ok(()) => {
                info!("screenshot saved to {}", png.display());
                exit.write(AppExit::Success);
            }
            Err(e) => {
                error!("cannot save the screenshot to {}: {e}", png.display());
                exit.write(AppExit::error());
            }
        },
    );
}

fn save(image: &Image, png: &Path, info: &ScreenshotInfo) -> Result<(), String> {
    let rgb = image.clone().try_into_dynamic().map_err(|e| e.to_string())?.to_rgb8();
    rgb.save(png).map_err(|e| e.to_string())?;
    let json = serde_json::to_string_pretty(info).map_err(|e| e.to_string())?;
    std::fs::write(png.with_extension("json"), json + "\n").map_err(|e| e.to_string())
}

/// `FILE.json` beside a screenshot: what is where, in the screenshot's pixels.
#[derive(Debug, Serialize)]
struct ScreenshotInfo {
    steps: u64,
    /// Physical pixels per logical pixel.
    scale_factor: f32,
    /// The field's floor colour.
    field: [u8; 3],
    /// The walls' and the obstacles' colours.
    wall: [u8; 3],
    obstacle: [u8; 3],
    /// The pixel of the world's origin, and pixels per world unit (world y points up, pixel
    /// y down; in space, along x at the origin: a perspective's scale changes with depth).
    origin_px: [f32; 2],
    px_per_unit: f32,
    swarms: Vec<SwarmPixels>,
}

#[derive(Debug, Serialize)]
struct SwarmPixels {
    name: String,
    color: [u8; 3],
    /// Robot radius in pixels (in space, at the swarm's first robot).
    radius_px: f32,
    /// Each robot: world position, then its pixel (x right, y down).
    robots: Vec<([f32; DIM], [f32; 2])>,
    goal_px: [f32; 2],
    star_radius_px: f32,
}

fn screenshot_info(world: &mut World) -> ScreenshotInfo {
    let mut windows = world.query_filtered::<&Window, With<PrimaryWindow>>();
    let scale_factor = windows.single(world).map_or(1.0, |w| w.scale_factor());
    let mut cameras = world.query_filtered::<(&Camera, &GlobalTransform), With<ViewerCamera>>();
    let (camera, camera_at) = cameras.single(world).expect("the viewer's camera");
    let to_px = |p: Vect| {
        camera
            .world_to_viewport(camera_at, translation(p))
            .map_or([f32::NAN; 2], |v| [v.x * scale_factor, v.y * scale_factor])
    };
    let px_per_unit = to_px(Vect::X)[0] - to_px(Vect::ZERO)[0];
    // Pixels per world unit at `p`, across the view (the same everywhere in the plane).
    let px_per_unit_at = |_p: Vect| -> f32 {
        #[cfg(not(feature = "dim3"))]
        return px_per_unit;
        #[cfg(feature = "dim3")]
        return Vec2::from(to_px(_p)).distance(Vec2::from(to_px(_p + camera_at.right().as_vec3())));
    };
    let colors = world.resource::<SwarmColors>();
    let mut swarms = Vec::new();
    for &swarm in &world.resource::<LiveScene>().swarms {
        let entity = world.entity(swarm);
        let (Some(spec), Some(state), Some(members)) =
            (entity.get::<Swarm>(), entity.get::<SwarmState>(), entity.get::<SwarmMembers>())
        else {
            continue;
        };
        let robots = members
            .robots()
            .iter()
            .filter_map(|&r| world.get::<Transform>(r))
            .map(|t| {
                let p = position(t.translation);
                (p.to_array(), to_px(p))
            })
            .collect();
        let first = members.robots().first();
        let radius = first.and_then(|&r| world.get::<Robot>(r)).map_or(0.0, |r| r.radius);
        let at = first.and_then(|&r| world.get::<Transform>(r)).map(|t| position(t.translation));
        let px_per_unit = px_per_unit_at(at.unwrap_or(Vect::ZERO));
        let star_px_per_unit = px_per_unit_at(spec.goal);
        swarms.push(SwarmPixels {
            name: entity.get::<Name>().map_or(String::new(), |n| n.to_string()),
            color: colors.get(swarm).to_srgba().to_u8_array_no_alpha(),
            radius_px: radius * px_per_unit,
            robots,
            goal_px: to_px(spec.goal),
            star_radius_px: star_radius(state.robot_radius) * star_px_per_unit,
        });
    }
    ScreenshotInfo {
        steps: world.resource::<crate::plugin::SwarmClock>().step,
        scale_factor,
        field: FIELD.to_srgba().to_u8_array_no_alpha(),
        wall: WALL.to_srgba().to_u8_array_no_alpha(),
        obstacle: OBSTACLE.to_srgba().to_u8_array_no_alpha(),
        origin_px: to_px(Vect::ZERO),
        px_per_unit,
        swarms,
    }
}
