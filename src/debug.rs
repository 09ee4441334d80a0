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
//! In space (`bevy_fuzzy_swarm3d`, its `debug` feature) the same things are drawn in 3-D:
//! robots, swarm radii and contact flashes as spheres (three great circles each), the goal's
//! star level with the goal, routes and force arrows in space, and balls, boxes and cylinders
//! as wire frames turned as their bodies are.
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

use crate::dim::rapier::prelude::Collider;
use crate::dim::{Vect, position, with_horizontal};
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
        outline_body(&mut gizmos, collider, transform, color);
    }
}

/// A fixed body's outline (a wire frame in space) in the overlay's group.
pub(crate) fn outline_body(
    gizmos: &mut Gizmos<SwarmGizmos>,
    collider: &Collider,
    at: &GlobalTransform,
    color: Srgba,
) {
    pen::outline(gizmos, collider, at, color);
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
        let at = position(transform.translation());
        pen::ring(&mut gizmos, at, robot.radius, colors.get(member.0), pen::RESOLUTION);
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
            pen::ring(&mut gizmos, state.centroid, state.radius, color.with_alpha(0.7), 96);
            pen::cross(&mut gizmos, state.centroid, state.robot_radius.max(4.0), color);
            if state.arrived_at.is_some() {
                let (radius, white) = (state.radius + 6.0, Color::WHITE.with_alpha(0.5));
                pen::ring(&mut gizmos, state.centroid, radius, white, pen::RESOLUTION);
            }
        }
        if settings.goals {
            // Flat, level with the goal in space.
            let star = star_points(star_radius(state.robot_radius)).into_iter();
            let star =
                star.map(|p| with_horizontal(swarm.goal, p + crate::dim::horizontal(swarm.goal)));
            pen::lineloop(&mut gizmos, star, Color::WHITE);
        }
        if settings.routes && !route.points.is_empty() {
            let way = std::iter::once(state.centroid).chain(route.points.iter().copied());
            pen::linestrip(&mut gizmos, way.chain(route.target), color.with_alpha(0.5));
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
        let p = position(transform.translation());
        for (force, color) in
            [(forces.internal, INTERNAL), (forces.goal, GOAL), (forces.swarm, SWARM)]
        {
            let tip = force * settings.force_scale;
            if tip.length() > 0.5 {
                pen::arrow(&mut gizmos, p, p + tip, color, robot.radius);
            }
        }
    }
}

/// A contact that started, flashing for [`SwarmDebugSettings::flash_seconds`].
struct Flash {
    at: Vect,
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
        let p = position(transform.translation());
        let at = robots
            .get(contact.other)
            .map_or(p, |(other, _)| (p + position(other.translation())) / 2.0);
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
        let fade = 1.0 - age;
        let (color, white) = (Color::from(color).with_alpha(fade), Color::WHITE.with_alpha(fade));
        pen::ring(&mut gizmos, flash.at, radius, color, pen::RESOLUTION);
        pen::ring(&mut gizmos, flash.at, radius * 0.7, white, pen::RESOLUTION);
    }
}

/// The gizmo calls that differ with the dimension: in the plane a ring is a circle and an
/// outline a polygon; in space a ring is a sphere (three great circles) and an outline the
/// collider's wire frame.
mod pen {
    use bevy::prelude::*;

    use super::SwarmGizmos;
    use crate::dim::Vect;
    use crate::dim::rapier::geometry::ColliderView;
    use crate::dim::rapier::prelude::Collider;

    type Pen<'a, 'w, 's> = &'a mut Gizmos<'w, 's, SwarmGizmos>;

    /// Bevy's own circle resolution.
    pub(super) const RESOLUTION: u32 = 32;

    pub(super) fn ring(g: Pen, at: Vect, radius: f32, color: impl Into<Color>, resolution: u32) {
        #[cfg(not(feature = "dim3"))]
        g.circle_2d(at, radius, color).resolution(resolution);
        #[cfg(feature = "dim3")]
        g.sphere(at, radius, color).resolution(resolution);
    }

    pub(super) fn cross(g: Pen, at: Vect, half: f32, color: impl Into<Color>) {
        #[cfg(not(feature = "dim3"))]
        g.cross_2d(at, half, color);
        #[cfg(feature = "dim3")]
        g.cross(at, half, color);
    }

    pub(super) fn lineloop(
        g: Pen,
        points: impl IntoIterator<Item = Vect>,
        color: impl Into<Color>,
    ) {
        #[cfg(not(feature = "dim3"))]
        g.lineloop_2d(points, color);
        #[cfg(feature = "dim3")]
        g.lineloop(points, color);
    }

    pub(super) fn linestrip(
        g: Pen,
        points: impl IntoIterator<Item = Vect>,
        color: impl Into<Color>,
    ) {
        #[cfg(not(feature = "dim3"))]
        g.linestrip_2d(points, color);
        #[cfg(feature = "dim3")]
        g.linestrip(points, color);
    }

    pub(super) fn arrow(g: Pen, from: Vect, to: Vect, color: impl Into<Color>, tip: f32) {
        #[cfg(not(feature = "dim3"))]
        g.arrow_2d(from, to, color).with_tip_length(tip);
        #[cfg(feature = "dim3")]
        g.arrow(from, to, color).with_tip_length(tip);
    }

    /// A fixed body's outline: balls, boxes and convex polygons (other shapes are not drawn).
    #[cfg(not(feature = "dim3"))]
    pub(super) fn outline(g: Pen, collider: &Collider, at: &GlobalTransform, color: Srgba) {
        let placed = at.compute_transform();
        let angle = placed.rotation.to_euler(EulerRot::ZYX).0;
        let at = Isometry2d::new(placed.translation.truncate(), Rot2::radians(angle));
        match collider.as_unscaled_typed_shape() {
            ColliderView::Ball(ball) => {
                g.circle_2d(at, ball.radius(), color);
            }
            ColliderView::Cuboid(cuboid) => {
                g.rect_2d(at, 2.0 * cuboid.half_extents(), color);
            }
            ColliderView::ConvexPolygon(polygon) => {
                g.lineloop_2d(polygon.points().map(|p| at.transform_point(p)), color);
            }
            _ => {}
        }
    }

    /// A fixed body's wire frame: balls, boxes and cylinders, turned as the body is (other
    /// shapes are not drawn).
    #[cfg(feature = "dim3")]
    pub(super) fn outline(g: Pen, collider: &Collider, at: &GlobalTransform, color: Srgba) {
        let placed = at.compute_transform();
        let at = Isometry3d::new(placed.translation, placed.rotation);
        match collider.as_unscaled_typed_shape() {
            ColliderView::Ball(ball) => {
                g.sphere(at, ball.radius(), color);
            }
            ColliderView::Cuboid(cuboid) => {
                g.cube(placed.with_scale(2.0 * cuboid.half_extents()), color);
            }
            ColliderView::Cylinder(cylinder) => {
                let shape = Cylinder::new(cylinder.radius(), 2.0 * cylinder.half_height());
                g.primitive_3d(&shape, at, color).resolution(RESOLUTION);
            }
            _ => {}
        }
    }
}
