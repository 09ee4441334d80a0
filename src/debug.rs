//! A light overlay for games (feature `debug`): [`SwarmDebugPlugin`] draws what the
//! [`SwarmPlugins`](crate::plugin::SwarmPlugins) steers, with gizmos only.
//!
//! It takes nothing over: no camera, no clear colour, no keys, no `Time<Virtual>`. Everything
//! it draws goes through its own gizmo config group, [`SwarmGizmos`], so a game turns it off,
//! thickens its lines or moves it to another render layer through Bevy's `GizmoConfigStore`,
//! and chooses what is drawn through the [`SwarmDebugSettings`] resource (reflected, so an
//! inspector edits it). It needs Bevy's `GizmoPlugin` (in `DefaultPlugins`), and its
//! `bevy_gizmos_render` feature for the lines to appear on screen; headless, they are
//! collected and dropped.
//!
//! What it draws: obstacles and walls as outlines; then, each in the swarm's colour ([`SwarmColor`], or the palette in the order
//! swarms appear): each robot's outline at its real radius; the swarm's centroid (eq. 10), its
//! radius `R` (eq. 12) as a ring, a second ring once it has arrived; the goal as a star; the
//! planned [`Route`] from the centroid; optionally each robot's internal, goal and swarm force
//! as arrows; and a ring that grows and fades where a true contact starts (red between swarms,
//! orange within one, yellow against obstacles and walls).
//!
//! ```no_run
//! use bevy::prelude::*;
//! use bevy_fuzzy_swarm::debug::{SwarmDebugPlugin, SwarmDebugSettings, SwarmGizmos};
//! use bevy_fuzzy_swarm::prelude::*;
//! use bevy_rapier2d::prelude::*;
//!
//! /// Tab shows and hides the overlay: the game's key, not the crate's.
//! fn toggle(keys: Res<ButtonInput<KeyCode>>, mut store: ResMut<GizmoConfigStore>) {
//!     if keys.just_pressed(KeyCode::Tab) {
//!         let (config, _) = store.config_mut::<SwarmGizmos>();
//!         config.enabled = !config.enabled;
//!     }
//! }
//!
//! App::new()
//!     .add_plugins(DefaultPlugins)
//!     .add_plugins(RapierPhysicsPlugin::<NoUserData>::default())
//!     .add_plugins(SwarmPlugins::default())
//!     .add_plugins(SwarmDebugPlugin {
//!         settings: SwarmDebugSettings { forces: true, ..default() },
//!     })
//!     .add_systems(Update, toggle)
//!     .run();
//! ```

use std::collections::HashMap;

use bevy::color::palettes::css;
use bevy::gizmos::GizmoPlugin;
use bevy::prelude::*;

use bevy_rapier2d::geometry::ColliderView;
use bevy_rapier2d::prelude::Collider;

use crate::plugin::{
    ContactKind, ContactStarted, MemberOf, Obstacle, Robot, RobotForces, Route, Swarm, SwarmClock,
    SwarmColor, SwarmState, Wall,
};

/// Draws the swarms with gizmos (see the [module docs](self)).
#[derive(Debug, Clone, Default)]
pub struct SwarmDebugPlugin {
    /// What is drawn at the start (the [`SwarmDebugSettings`] resource afterwards).
    pub settings: SwarmDebugSettings,
}

/// The gizmo config group everything the debug overlay (and the viewer's) draws goes through.
#[derive(Default, Reflect, GizmoConfigGroup)]
pub struct SwarmGizmos;

/// What [`SwarmDebugPlugin`] draws; change it at run time.
#[derive(Resource, Reflect, Debug, Clone, PartialEq)]
#[reflect(Resource, Default)]
pub struct SwarmDebugSettings {
    /// Each robot's outline at its radius.
    pub robots: bool,
    /// Each swarm's centroid, radius ring and arrival ring.
    pub swarms: bool,
    /// Each swarm's goal as a star.
    pub goals: bool,
    /// Each swarm's planned route, from its centroid.
    pub routes: bool,
    /// The outlines of obstacles and walls (balls, boxes and convex polygons).
    pub obstacles: bool,
    /// Each robot's internal, goal and swarm force as arrows.
    pub forces: bool,
    /// Arrow length per unit of force (the forces are velocities: seconds).
    pub force_scale: f32,
    /// A fading ring where each true contact starts.
    pub contacts: bool,
    /// Seconds (real time) a contact ring lasts.
    pub flash_seconds: f32,
}

impl Default for SwarmDebugSettings {
    /// Everything but the force arrows.
    fn default() -> Self {
        Self {
            robots: true,
            swarms: true,
            goals: true,
            routes: true,
            obstacles: true,
            forces: false,
            force_scale: 1.0,
            contacts: true,
            flash_seconds: 0.8,
        }
    }
}

/// The overlay's systems, in `Update` (order other drawing before or after them).
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct SwarmDebugSystems;

impl Plugin for SwarmDebugPlugin {
    fn build(&self, app: &mut App) {
        app.insert_resource(self.settings.clone())
            .register_type::<SwarmDebugSettings>()
            .init_gizmo_group::<SwarmGizmos>()
            .init_resource::<SwarmColors>()
            .init_resource::<Flashes>()
            .add_message::<ContactStarted>()
            .add_systems(
                Update,
                (
                    assign_colors,
                    (draw_fixed_bodies, draw_robots, draw_swarms, draw_forces, flash_contacts),
                )
                    .chain()
                    .in_set(SwarmDebugSystems),
            );
    }

    fn finish(&self, app: &mut App) {
        assert!(
            app.is_plugin_added::<GizmoPlugin>(),
            "SwarmDebugPlugin draws with gizmos: add Bevy's GizmoPlugin (in DefaultPlugins)"
        );
    }
}

const OBSTACLE: Srgba = css::SILVER;
const WALL: Srgba = css::SLATE_GRAY;
const INTERNAL: Srgba = css::AQUA;
const GOAL: Srgba = css::GOLD;
const SWARM: Srgba = css::HOT_PINK;

/// Each swarm's colour: its [`SwarmColor`], or the palette in the order swarms were seen.
#[derive(Resource, Default)]
pub(crate) struct SwarmColors(HashMap<Entity, Color>);

impl SwarmColors {
    pub(crate) fn get(&self, swarm: Entity) -> Color {
        self.0.get(&swarm).copied().unwrap_or(Color::WHITE)
    }
}

fn assign_colors(
    mut colors: ResMut<SwarmColors>,
    swarms: Query<(Entity, Option<&SwarmColor>), With<Swarm>>,
) {
    colors.0.retain(|&e, _| swarms.contains(e));
    for (entity, color) in &swarms {
        let next = colors.0.len();
        colors.0.entry(entity).or_insert_with(|| {
            let [r, g, b] = color.copied().unwrap_or_else(|| SwarmColor::nth(next)).0;
            Color::srgb_u8(r, g, b)
        });
    }
}

/// The outer radius of a goal star for a swarm of robots of `robot_radius`.
pub(crate) fn star_radius(robot_radius: f32) -> f32 {
    3.0 * robot_radius.max(4.0)
}

/// A five-pointed star's outline, outer radius `r`, one point up.
pub(crate) fn star_points(r: f32) -> [Vec2; 10] {
    std::array::from_fn(|k| {
        let angle = std::f32::consts::FRAC_PI_2 + k as f32 * std::f32::consts::PI / 5.0;
        let radius = if k % 2 == 0 { r } else { 0.42 * r };
        Vec2::from_angle(angle) * radius
    })
}

/// Obstacles and walls: each one's collider, where it is, and whether it is a wall.
type FixedBodies<'w, 's> = Query<
    'w,
    's,
    (&'static Collider, &'static GlobalTransform, Has<Wall>),
    Or<(With<Obstacle>, With<Wall>)>,
>;

/// Obstacles and walls, outlined from their collider's shape.
fn draw_fixed_bodies(
    mut gizmos: Gizmos<SwarmGizmos>,
    settings: Res<SwarmDebugSettings>,
    bodies: FixedBodies,
) {
    if !settings.obstacles {
        return;
    }
    for (collider, transform, is_wall) in &bodies {
        let color = if is_wall { WALL } else { OBSTACLE };
        let placed = transform.compute_transform();
        let angle = placed.rotation.to_euler(EulerRot::ZYX).0;
        let at = Isometry2d::new(placed.translation.truncate(), Rot2::radians(angle));
        match collider.as_unscaled_typed_shape() {
            ColliderView::Ball(ball) => {
                gizmos.circle_2d(at, ball.radius(), color);
            }
            ColliderView::Cuboid(cuboid) => {
                gizmos.rect_2d(at, 2.0 * cuboid.half_extents(), color);
            }
            ColliderView::ConvexPolygon(polygon) => {
                gizmos.lineloop_2d(polygon.points().map(|p| at.transform_point(p)), color);
            }
            _ => {}
        }
    }
}

fn draw_robots(
    mut gizmos: Gizmos<SwarmGizmos>,
    settings: Res<SwarmDebugSettings>,
    colors: Res<SwarmColors>,
    robots: Query<(&GlobalTransform, &Robot, &MemberOf)>,
) {
    if !settings.robots {
        return;
    }
    for (transform, robot, member) in &robots {
        gizmos.circle_2d(transform.translation().truncate(), robot.radius, colors.get(member.0));
    }
}

/// Each swarm's centroid (a cross), its radius `R` (eq. 12) as a ring, an arrival ring, its
/// goal star and its route.
fn draw_swarms(
    mut gizmos: Gizmos<SwarmGizmos>,
    settings: Res<SwarmDebugSettings>,
    colors: Res<SwarmColors>,
    swarms: Query<(Entity, &Swarm, &SwarmState, &Route)>,
) {
    for (entity, swarm, state, route) in &swarms {
        if state.robots == 0 {
            continue;
        }
        let color = colors.get(entity);
        if settings.swarms {
            gizmos.circle_2d(state.centroid, state.radius, color.with_alpha(0.7)).resolution(96);
            gizmos.cross_2d(state.centroid, state.robot_radius.max(4.0), color);
            if state.arrived_at.is_some() {
                gizmos.circle_2d(state.centroid, state.radius + 6.0, Color::WHITE.with_alpha(0.5));
            }
        }
        if settings.goals {
            let star = star_points(star_radius(state.robot_radius));
            gizmos.lineloop_2d(star.into_iter().map(|p| p + swarm.goal), Color::WHITE);
        }
        if settings.routes && !route.points.is_empty() {
            let way = std::iter::once(state.centroid).chain(route.points.iter().copied());
            gizmos.linestrip_2d(way.chain(route.target), color.with_alpha(0.5));
        }
    }
}

fn draw_forces(
    mut gizmos: Gizmos<SwarmGizmos>,
    settings: Res<SwarmDebugSettings>,
    robots: Query<(&GlobalTransform, &RobotForces, &Robot)>,
) {
    if !settings.forces {
        return;
    }
    for (transform, forces, robot) in &robots {
        let p = transform.translation().truncate();
        for (force, color) in
            [(forces.internal, INTERNAL), (forces.goal, GOAL), (forces.swarm, SWARM)]
        {
            let tip = force * settings.force_scale;
            if tip.length() > 0.5 {
                gizmos.arrow_2d(p, p + tip, color).with_tip_length(robot.radius);
            }
        }
    }
}

/// A contact that started, flashing for [`SwarmDebugSettings::flash_seconds`].
struct Flash {
    at: Vec2,
    radius: f32,
    kind: ContactKind,
    since: f32,
}

/// Flashes still showing.
#[derive(Resource, Default)]
struct Flashes(Vec<Flash>);

/// A ring that grows and fades where each true contact started (cleared when the clock goes
/// back, as on a restart).
#[allow(clippy::too_many_arguments)]
fn flash_contacts(
    mut gizmos: Gizmos<SwarmGizmos>,
    mut started: MessageReader<ContactStarted>,
    mut flashes: ResMut<Flashes>,
    settings: Res<SwarmDebugSettings>,
    time: Res<Time<Real>>,
    robots: Query<(&GlobalTransform, &Robot)>,
    clock: Option<Res<SwarmClock>>,
    mut last_step: Local<u64>,
) {
    let now = time.elapsed_secs();
    let step = clock.map_or(0, |c| c.step);
    if step < *last_step {
        flashes.0.clear();
    }
    *last_step = step;
    for contact in started.read() {
        if !settings.contacts {
            continue;
        }
        let Ok((transform, robot)) = robots.get(contact.robot) else { continue };
        let p = transform.translation().truncate();
        let at = robots
            .get(contact.other)
            .map_or(p, |(other, _)| (p + other.translation().truncate()) / 2.0);
        flashes.0.push(Flash { at, radius: robot.radius, kind: contact.kind, since: now });
    }
    flashes.0.retain(|f| settings.contacts && now - f.since < settings.flash_seconds);
    for flash in &flashes.0 {
        let age = (now - flash.since) / settings.flash_seconds.max(1e-3);
        let color = match flash.kind {
            ContactKind::Inter => css::RED,
            ContactKind::Intra => css::ORANGE,
            ContactKind::Obstacle | ContactKind::Wall => css::YELLOW,
        };
        let radius = flash.radius * (1.5 + 3.0 * age);
        gizmos.circle_2d(flash.at, radius, Color::from(color).with_alpha(1.0 - age));
        gizmos.circle_2d(flash.at, radius * 0.7, Color::WHITE.with_alpha(1.0 - age));
    }
}
