use bevy::prelude::*;

use super::{Motion, SwarmScene};
use crate::dim::rapier::prelude::*;
use crate::dim::{Coords, Vect};
use crate::plugin::{Obstacle, Patrol, RoutingSettings, SpawnSwarm, SwarmColor, SwarmSpec, Wall};

/// Thickness of the wall boxes laid just outside the field.
#[cfg(not(feature = "dim3"))]
const WALL_THICKNESS: f32 = 50.0;

/// Spawns a scene into `world`: walls, obstacles, then the swarms in file order. Returns the
/// swarm entities in file order, and sets the scene's [`Steering`](crate::plugin::Steering),
/// and its [`Actuation`](crate::plugin::Actuation) and whether routes are planned where the
/// scene (or its profile) says. The app needs `SwarmPlugins` and Rapier to run it.
///
/// ```
/// use bevy::prelude::*;
/// use bevy_fuzzy_swarm::scene::{SwarmScene, spawn_scene};
///
/// let scene = SwarmScene::parse(
///     r#"(name: "one", swarms: [(name: "a", robots: 3, spawn: Grid(center: (100.0, 100.0), spacing: 40.0), goal: (900.0, 900.0))])"#,
///     "one.ron",
/// )
/// .unwrap();
/// let mut world = World::new();
/// let swarms = spawn_scene(&mut world, &scene);
/// assert_eq!(swarms.len(), 1);
/// ```
pub fn spawn_scene(world: &mut World, scene: &SwarmScene) -> Vec<Entity> {
    world.insert_resource(scene.controller);
    world.insert_resource(scene.noise);
    world.insert_resource(scene.sensing);
    if let Some(actuation) = scene.actuation {
        world.insert_resource(actuation);
    }
    if let Some(enabled) = scene.routing {
        let mut routing = world.get_resource::<RoutingSettings>().copied().unwrap_or_default();
        routing.enabled = enabled;
        world.insert_resource(routing);
    }
    for part in static_parts(scene, Vect::ZERO) {
        let wall = part.wall;
        let (body, patrol) = part.body();
        let mut e = world.spawn(body);
        if let Some(patrol) = patrol {
            e.insert(patrol);
        }
        if wall {
            e.insert(Wall)
        } else {
            e.insert(Obstacle)
        };
    }
    swarm_specs(scene, Vect::ZERO)
        .map(|(spec, color)| {
            let swarm = world.spawn_swarm(spec);
            world.entity_mut(swarm).insert(color);
            swarm
        })
        .collect()
}

/// A wall or obstacle of a scene.
pub(crate) struct StaticPart {
    /// A wall ([`Wall`]) or an obstacle ([`Obstacle`]).
    pub(crate) wall: bool,
    collider: Collider,
    transform: Transform,
    /// How a moving obstacle moves (a kinematic body); `None`: a fixed body.
    patrol: Option<Patrol>,
}

impl StaticPart {
    /// A wall or an obstacle with its collider, pose and patrol.
    pub(crate) fn new(
        wall: bool,
        collider: Collider,
        transform: Transform,
        patrol: Option<Patrol>,
    ) -> Self {
        Self { wall, collider, transform, patrol }
    }

    /// Its name, body (fixed, or kinematic with its [`Patrol`]), collider and pose (the
    /// marker is the caller's to add).
    pub(crate) fn body(self) -> (impl Bundle, Option<Patrol>) {
        let name = Name::new(if self.wall { "wall" } else { "obstacle" });
        let body = match self.patrol {
            Some(_) => RigidBody::KinematicPositionBased,
            None => RigidBody::Fixed,
        };
        ((name, body, self.collider, self.transform), self.patrol)
    }
}

/// How an obstacle whose reference point is at `reference` moves: a patrol from there
/// through its points (shifted by `offset`), or none.
pub(crate) fn patrol_of(motion: &Motion, reference: Coords, offset: Vect) -> Option<Patrol> {
    match motion {
        Motion::Fixed => None,
        Motion::Patrol { points, speed } => {
            let start = Vect::from(reference) + offset;
            let corners = points.iter().map(|&p| Vect::from(p) + offset);
            Some(Patrol::new(std::iter::once(start).chain(corners), *speed))
        }
    }
}

#[cfg(feature = "dim3")]
pub(crate) use super::space::static_parts;

/// The scene's walls (when it has them) and obstacles, shifted by `offset`.
#[cfg(not(feature = "dim3"))]
pub(crate) fn static_parts(scene: &SwarmScene, offset: Vec2) -> Vec<StaticPart> {
    use super::ObstacleSpec;
    let mut parts = Vec::new();
    let at = |p: Vec2| Transform::from_translation((p + offset).extend(0.0));
    let (w, h) = scene.world.size;
    if scene.world.has_walls() {
        let t = WALL_THICKNESS;
        for (center, half) in [
            (Vec2::new(w / 2.0, -t / 2.0), Vec2::new(w / 2.0 + t, t / 2.0)),
            (Vec2::new(w / 2.0, h + t / 2.0), Vec2::new(w / 2.0 + t, t / 2.0)),
            (Vec2::new(-t / 2.0, h / 2.0), Vec2::new(t / 2.0, h / 2.0 + t)),
            (Vec2::new(w + t / 2.0, h / 2.0), Vec2::new(t / 2.0, h / 2.0 + t)),
        ] {
            let collider = Collider::cuboid(half.x, half.y);
            parts.push(StaticPart::new(true, collider, at(center), None));
        }
    }
    for obstacle in &scene.obstacles {
        let patrol = patrol_of(obstacle.motion(), obstacle.reference(), offset);
        let (collider, transform) = match obstacle {
            &ObstacleSpec::Circle { center, radius, .. } => {
                (Collider::ball(radius), at(center.into()))
            }
            &ObstacleSpec::Rect { center, size, angle, .. } => (
                Collider::cuboid(size.0 / 2.0, size.1 / 2.0),
                at(center.into()).with_rotation(Quat::from_rotation_z(angle.to_radians())),
            ),
            ObstacleSpec::Polygon(points, motion) => {
                // A fixed polygon is laid out in the world's frame; a moving one round its
                // reference point, which its pose then moves.
                let origin = match motion {
                    Motion::Fixed => Vec2::ZERO,
                    Motion::Patrol { .. } => Vec2::from(obstacle.reference()),
                };
                let points: Vec<Vec2> = points.iter().map(|&p| Vec2::from(p) - origin).collect();
                let Some(collider) = Collider::convex_hull(&points) else { continue };
                (collider, at(origin))
            }
        };
        parts.push(StaticPart::new(false, collider, transform, patrol));
    }
    parts
}

/// The scene's swarms as [`SwarmSpec`]s with their colours, shifted by `offset`, in file
/// order.
pub(crate) fn swarm_specs(
    scene: &SwarmScene,
    offset: Vect,
) -> impl Iterator<Item = (SwarmSpec, SwarmColor)> + '_ {
    scene.swarms.iter().map(move |s| {
        let spec = SwarmSpec {
            name: s.name.clone(),
            goal: s.goal + offset,
            arrival_radius: s.arrival_radius,
            controllers: s.controllers.clone(),
            robot: s.robot,
            positions: s.positions.iter().map(|&p| p + offset).collect(),
            waypoints: s.waypoints.iter().map(|&p| p + offset).collect(),
            formation: s.formation.clone(),
        };
        (spec, SwarmColor(s.color))
    })
}
