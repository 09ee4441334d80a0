use bevy::prelude::*;
use bevy_rapier2d::prelude::*;

use super::{ObstacleSpec, Scene};
use crate::plugin::{Obstacle, SpawnSwarm, SwarmColor, SwarmSpec, Wall};

/// Thickness of the wall boxes laid just outside the field.
const WALL_THICKNESS: f32 = 50.0;

/// Spawns a scene into `world`: walls, obstacles, then the swarms in file order. Returns the
/// swarm entities in file order, and sets the scene's [`SwarmController`](crate::plugin::SwarmController). The app needs `FuzzySwarmPlugin` and Rapier to run it.
///
/// ```
/// use bevy::prelude::*;
/// use bevy_fuzzy_swarm::scene::{Scene, spawn_scene};
///
/// let scene = Scene::parse(
///     r#"(name: "one", swarms: [(name: "a", robots: 3, spawn: Grid(center: (100.0, 100.0), spacing: 40.0), goal: (900.0, 900.0))])"#,
///     "one.ron",
/// )
/// .unwrap();
/// let mut world = World::new();
/// let swarms = spawn_scene(&mut world, &scene);
/// assert_eq!(swarms.len(), 1);
/// ```
pub fn spawn_scene(world: &mut World, scene: &Scene) -> Vec<Entity> {
    world.insert_resource(scene.controller);
    let (w, h) = scene.world.size;
    if scene.world.walls {
        let t = WALL_THICKNESS;
        for (center, half) in [
            (Vec2::new(w / 2.0, -t / 2.0), Vec2::new(w / 2.0 + t, t / 2.0)),
            (Vec2::new(w / 2.0, h + t / 2.0), Vec2::new(w / 2.0 + t, t / 2.0)),
            (Vec2::new(-t / 2.0, h / 2.0), Vec2::new(t / 2.0, h / 2.0 + t)),
            (Vec2::new(w + t / 2.0, h / 2.0), Vec2::new(t / 2.0, h / 2.0 + t)),
        ] {
            world.spawn((
                Wall,
                Name::new("wall"),
                RigidBody::Fixed,
                Collider::cuboid(half.x, half.y),
                Transform::from_xyz(center.x, center.y, 0.0),
            ));
        }
    }
    for obstacle in &scene.obstacles {
        let (collider, transform) = match obstacle {
            &ObstacleSpec::Circle { center, radius } => {
                (Collider::ball(radius), Transform::from_xyz(center.0, center.1, 0.0))
            }
            &ObstacleSpec::Rect { center, size, angle } => (
                Collider::cuboid(size.0 / 2.0, size.1 / 2.0),
                Transform::from_xyz(center.0, center.1, 0.0)
                    .with_rotation(Quat::from_rotation_z(angle.to_radians())),
            ),
            ObstacleSpec::Polygon(points) => {
                let points: Vec<Vec2> = points.iter().map(|&p| Vec2::from(p)).collect();
                let Some(collider) = Collider::convex_hull(&points) else { continue };
                (collider, Transform::IDENTITY)
            }
        };
        world.spawn((Obstacle, Name::new("obstacle"), RigidBody::Fixed, collider, transform));
    }
    scene
        .swarms
        .iter()
        .map(|s| {
            let swarm = world.spawn_swarm(SwarmSpec {
                name: s.name.clone(),
                goal: s.goal,
                arrival_radius: s.arrival_radius,
                controllers: s.controllers.clone(),
                robot: s.robot,
                positions: s.positions.clone(),
                waypoints: s.waypoints.clone(),
                formation: s.formation.clone(),
            });
            world.entity_mut(swarm).insert(SwarmColor(s.color));
            swarm
        })
        .collect()
}
