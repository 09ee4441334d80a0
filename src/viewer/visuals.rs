//! Meshes: the field, walls, obstacles, robots and goal stars.

use std::collections::HashMap;

use bevy::asset::RenderAssetUsages;
use bevy::ecs::system::SystemParam;
use bevy::mesh::{Indices, PrimitiveTopology};
use bevy::prelude::*;
use bevy_rapier2d::geometry::ColliderView;
use bevy_rapier2d::prelude::Collider;

use super::ViewerSystems;
use crate::debug::{SwarmColors, star_points, star_radius};
use crate::plugin::{MemberOf, Obstacle, Robot, Swarm, SwarmState, Wall};

/// Behind everything (the window's clear colour).
pub(crate) const BACKDROP: Color = Color::srgb_u8(0x0e, 0x11, 0x16);
/// The field's floor.
pub(crate) const FIELD: Color = Color::srgb_u8(0x1c, 0x22, 0x2b);
pub(crate) const WALL: Color = Color::srgb_u8(0x5c, 0x66, 0x75);
pub(crate) const OBSTACLE: Color = Color::srgb_u8(0x8b, 0x93, 0xa0);

/// Depths (2-D draws in z order): floor, obstacles, goals, robots.
const Z_FIELD: f32 = -10.0;
const Z_OBSTACLE: f32 = -2.0;
const Z_GOAL: f32 = -1.0;

/// The rectangle the scene plays in: drawn as the floor and framed by the camera. Without it
/// the camera frames the robots and goals it first sees.
#[derive(Resource, Debug, Clone, Copy, PartialEq)]
pub struct ViewerField {
    /// Lower-left corner.
    pub min: Vec2,
    /// Upper-right corner.
    pub max: Vec2,
}

/// Meshes and materials shared by every entity drawn with them.
#[derive(Resource, Default)]
struct Shapes {
    discs: HashMap<u32, Handle<Mesh>>,
    materials: HashMap<[u8; 4], Handle<ColorMaterial>>,
}

impl Shapes {
    fn disc(&mut self, meshes: &mut Assets<Mesh>, radius: f32) -> Handle<Mesh> {
        self.discs
            .entry(radius.to_bits())
            .or_insert_with(|| meshes.add(Circle::new(radius).mesh().resolution(48)))
            .clone()
    }

    fn material(
        &mut self,
        materials: &mut Assets<ColorMaterial>,
        color: Color,
    ) -> Handle<ColorMaterial> {
        self.materials
            .entry(color.to_srgba().to_u8_array())
            .or_insert_with(|| materials.add(ColorMaterial::from_color(color)))
            .clone()
    }
}

/// What drawing a mesh takes: the asset stores and the shared handles.
#[derive(SystemParam)]
struct Paint<'w> {
    meshes: ResMut<'w, Assets<Mesh>>,
    materials: ResMut<'w, Assets<ColorMaterial>>,
    shapes: ResMut<'w, Shapes>,
}

impl Paint<'_> {
    fn disc(&mut self, radius: f32) -> Handle<Mesh> {
        self.shapes.disc(&mut self.meshes, radius)
    }

    fn mesh(&mut self, mesh: impl Into<Mesh>) -> Handle<Mesh> {
        self.meshes.add(mesh)
    }

    fn material(&mut self, color: Color) -> MeshMaterial2d<ColorMaterial> {
        MeshMaterial2d(self.shapes.material(&mut self.materials, color))
    }
}

/// Walls and obstacles not drawn yet.
type UndrawnBodies<'w, 's> = Query<
    'w,
    's,
    (Entity, &'static Collider, &'static Transform, Has<Wall>),
    (Or<(With<Wall>, With<Obstacle>)>, Without<Drawn>),
>;

/// Marks an entity the viewer has given a mesh.
#[derive(Component)]
struct Drawn;

/// The star drawn at a swarm's goal.
#[derive(Component)]
pub(crate) struct GoalStar(pub(crate) Entity);

pub(super) fn plugin(app: &mut App) {
    app.init_resource::<Shapes>().add_systems(
        Update,
        (
            draw_field,
            despawn_orphan_shapes,
            draw_fixed_bodies,
            move_body_shapes,
            draw_robots,
            place_goal_stars,
        )
            .chain()
            .in_set(ViewerSystems::Draw),
    );
}

#[derive(Component)]
struct Floor;

fn draw_field(
    mut commands: Commands,
    field: Option<Res<ViewerField>>,
    floor: Query<Entity, With<Floor>>,
    mut paint: Paint,
) {
    let Some(field) = field else { return };
    if !field.is_changed() && !floor.is_empty() {
        return;
    }
    for e in &floor {
        commands.entity(e).despawn();
    }
    let size = field.max - field.min;
    let center = (field.min + field.max) / 2.0;
    commands.spawn((
        Floor,
        Name::new("field"),
        Mesh2d(paint.mesh(Rectangle::new(size.x, size.y))),
        paint.material(FIELD),
        Transform::from_xyz(center.x, center.y, Z_FIELD),
    ));
}

/// Walls and obstacles, filled from their collider's shape (drawn by an entity of their own,
/// so the bodies' transforms stay untouched).
fn draw_fixed_bodies(mut commands: Commands, bodies: UndrawnBodies, mut paint: Paint) {
    for (entity, collider, transform, is_wall) in &bodies {
        commands.entity(entity).insert(Drawn);
        let mesh = match collider.as_unscaled_typed_shape() {
            ColliderView::Ball(ball) => paint.disc(ball.radius()),
            ColliderView::Cuboid(cuboid) => {
                let half = cuboid.half_extents();
                paint.mesh(Rectangle::new(2.0 * half.x, 2.0 * half.y))
            }
            ColliderView::ConvexPolygon(polygon) => {
                let points: Vec<Vec2> = polygon.points().collect();
                let center = points.iter().copied().sum::<Vec2>() / points.len().max(1) as f32;
                paint.mesh(fan_mesh(center, &points))
            }
            _ => continue,
        };
        let color = if is_wall { WALL } else { OBSTACLE };
        let mut at = *transform;
        at.translation.z = Z_OBSTACLE;
        commands.spawn((
            BodyShape(entity),
            Name::new(if is_wall { "wall shape" } else { "obstacle shape" }),
            Mesh2d(mesh),
            paint.material(color),
            at,
        ));
    }
}

/// The drawn shape of a wall or obstacle.
#[derive(Component)]
struct BodyShape(Entity);

/// Shapes whose body is gone (a restart) go too.
/// Shapes follow their bodies where those move (a patrolling obstacle, a game's body).
fn move_body_shapes(
    mut shapes: Query<(&BodyShape, &mut Transform)>,
    bodies: Query<&Transform, (Changed<Transform>, Without<BodyShape>)>,
) {
    for (shape, mut at) in &mut shapes {
        if let Ok(body) = bodies.get(shape.0) {
            let z = at.translation.z;
            at.set_if_neq(Transform {
                translation: body.translation.truncate().extend(z),
                ..*body
            });
        }
    }
}

fn despawn_orphan_shapes(
    mut commands: Commands,
    shapes: Query<(Entity, &BodyShape)>,
    bodies: Query<(), With<Drawn>>,
) {
    for (entity, shape) in &shapes {
        if !bodies.contains(shape.0) {
            commands.entity(entity).despawn();
        }
    }
}

fn draw_robots(
    mut commands: Commands,
    robots: Query<(Entity, &Robot, &MemberOf), Without<Drawn>>,
    colors: Res<SwarmColors>,
    mut paint: Paint,
) {
    for (entity, robot, member) in &robots {
        commands.entity(entity).insert((
            Drawn,
            Mesh2d(paint.disc(robot.radius)),
            paint.material(colors.get(member.0)),
        ));
    }
}

fn place_goal_stars(
    mut commands: Commands,
    swarms: Query<(Entity, &Swarm, &SwarmState)>,
    mut stars: Query<(Entity, &GoalStar, &mut Transform)>,
    colors: Res<SwarmColors>,
    mut paint: Paint,
) {
    let mut starred = Vec::new();
    for (star, goal_of, mut transform) in &mut stars {
        match swarms.get(goal_of.0) {
            Ok((_, swarm, _)) => {
                transform.translation = swarm.goal.extend(Z_GOAL);
                starred.push(goal_of.0);
            }
            Err(_) => commands.entity(star).despawn(),
        }
    }
    for (entity, swarm, state) in &swarms {
        if starred.contains(&entity) || state.robots == 0 {
            continue;
        }
        let points = star_points(star_radius(state.robot_radius));
        commands.spawn((
            GoalStar(entity),
            Name::new("goal"),
            Mesh2d(paint.mesh(fan_mesh(Vec2::ZERO, &points))),
            paint.material(colors.get(entity)),
            Transform::from_translation(swarm.goal.extend(Z_GOAL)),
        ));
    }
}

/// A triangle fan from `center` over `outline` (which must be star-shaped about `center`:
/// a convex polygon about its centroid, the star about its middle).
fn fan_mesh(center: Vec2, outline: &[Vec2]) -> Mesh {
    let mut positions = vec![[center.x, center.y, 0.0]];
    positions.extend(outline.iter().map(|p| [p.x, p.y, 0.0]));
    let n = outline.len() as u32;
    let indices: Vec<u32> = (0..n).flat_map(|k| [0, 1 + k, 1 + (k + 1) % n]).collect();
    let normals = vec![[0.0, 0.0, 1.0]; positions.len()];
    let uvs = vec![[0.0, 0.0]; positions.len()];
    Mesh::new(PrimitiveTopology::TriangleList, RenderAssetUsages::default())
        .with_inserted_attribute(Mesh::ATTRIBUTE_POSITION, positions)
        .with_inserted_attribute(Mesh::ATTRIBUTE_NORMAL, normals)
        .with_inserted_attribute(Mesh::ATTRIBUTE_UV_0, uvs)
        .with_inserted_indices(Indices::U32(indices))
}
