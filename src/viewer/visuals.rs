//! Meshes: the field, walls, obstacles, robots and goal stars.

use std::collections::HashMap;

use bevy::asset::RenderAssetUsages;
use bevy::ecs::system::SystemParam;
use bevy::mesh::{Indices, PrimitiveTopology};
use bevy::prelude::*;

use super::ViewerSystems;
use crate::debug::{SwarmColors, star_points, star_radius};
use crate::dim::Vect;
use crate::dim::rapier::geometry::ColliderView;
use crate::dim::rapier::prelude::Collider;
use crate::plugin::{MemberOf, Obstacle, Robot, Swarm, SwarmState, Wall};

/// What the plane draws with: flat meshes and flat colours, layered by depth.
#[cfg(not(feature = "dim3"))]
mod kind {
    use bevy::prelude::*;
    /// A mesh on screen.
    pub(super) type MeshOn = Mesh2d;
    /// Its material.
    pub(super) type Material = ColorMaterial;
    /// A material on screen.
    pub(super) type MaterialOn = MeshMaterial2d<ColorMaterial>;
    pub(super) fn material(color: Color, _lit: bool) -> Material {
        ColorMaterial::from_color(color)
    }
}

/// What space draws with: lit meshes (robots and goals unlit, in their swarm's colour).
#[cfg(feature = "dim3")]
mod kind {
    use bevy::prelude::*;
    /// A mesh on screen.
    pub(super) type MeshOn = Mesh3d;
    /// Its material.
    pub(super) type Material = StandardMaterial;
    /// A material on screen.
    pub(super) type MaterialOn = MeshMaterial3d<StandardMaterial>;
    pub(super) fn material(color: Color, lit: bool) -> Material {
        StandardMaterial {
            base_color: color,
            unlit: !lit,
            perceptual_roughness: 0.8,
            cull_mode: None,
            ..default()
        }
    }
}
use kind::{Material, MaterialOn, MeshOn};

/// Behind everything (the window's clear colour).
pub(crate) const BACKDROP: Color = Color::srgb_u8(0x0e, 0x11, 0x16);
/// The field's floor.
pub(crate) const FIELD: Color = Color::srgb_u8(0x1c, 0x22, 0x2b);
pub(crate) const WALL: Color = Color::srgb_u8(0x5c, 0x66, 0x75);
pub(crate) const OBSTACLE: Color = Color::srgb_u8(0x8b, 0x93, 0xa0);

/// Depths (2-D draws in z order): floor, obstacles, goals, robots.
#[cfg(not(feature = "dim3"))]
const Z_FIELD: f32 = -10.0;
#[cfg(not(feature = "dim3"))]
const Z_OBSTACLE: f32 = -2.0;
#[cfg(not(feature = "dim3"))]
const Z_GOAL: f32 = -1.0;

/// `p` where it is drawn: at depth `z` in the plane, where it is in space.
fn drawn_at(p: Vect, _z: f32) -> Vec3 {
    #[cfg(not(feature = "dim3"))]
    return p.extend(_z);
    #[cfg(feature = "dim3")]
    return p;
}

/// The rectangle the scene plays in (a box in space: its floor is drawn at its lowest `z`):
/// drawn as the floor and framed by the camera. Without it the camera frames the robots and
/// goals it first sees.
#[derive(Resource, Debug, Clone, Copy, PartialEq)]
pub struct ViewerField {
    /// Lower-left corner.
    pub min: Vect,
    /// Upper-right corner.
    pub max: Vect,
}

/// Meshes and materials shared by every entity drawn with them.
#[derive(Resource, Default)]
struct Shapes {
    discs: HashMap<u32, Handle<Mesh>>,
    materials: HashMap<([u8; 4], bool), Handle<Material>>,
}

impl Shapes {
    fn disc(&mut self, meshes: &mut Assets<Mesh>, radius: f32) -> Handle<Mesh> {
        self.discs.entry(radius.to_bits()).or_insert_with(|| meshes.add(round_mesh(radius))).clone()
    }

    fn material(
        &mut self,
        materials: &mut Assets<Material>,
        color: Color,
        lit: bool,
    ) -> Handle<Material> {
        self.materials
            .entry((color.to_srgba().to_u8_array(), lit))
            .or_insert_with(|| materials.add(kind::material(color, lit)))
            .clone()
    }
}

/// What drawing a mesh takes: the asset stores and the shared handles.
#[derive(SystemParam)]
struct Paint<'w> {
    meshes: ResMut<'w, Assets<Mesh>>,
    materials: ResMut<'w, Assets<Material>>,
    shapes: ResMut<'w, Shapes>,
}

impl Paint<'_> {
    fn disc(&mut self, radius: f32) -> Handle<Mesh> {
        self.shapes.disc(&mut self.meshes, radius)
    }

    fn mesh(&mut self, mesh: impl Into<Mesh>) -> Handle<Mesh> {
        self.meshes.add(mesh)
    }

    /// A flat colour (robots, goals).
    fn material(&mut self, color: Color) -> MaterialOn {
        MaterialOn::from(self.shapes.material(&mut self.materials, color, false))
    }

    /// A colour the lights shade in space (the floor, walls and obstacles; flat in the plane).
    fn lit(&mut self, color: Color) -> MaterialOn {
        MaterialOn::from(self.shapes.material(&mut self.materials, color, true))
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
    #[cfg(feature = "dim3")]
    app.add_systems(Update, outline_walls.in_set(ViewerSystems::Draw));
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
    #[cfg(not(feature = "dim3"))]
    let at = Transform::from_xyz(center.x, center.y, Z_FIELD);
    // In space: the box's floor.
    #[cfg(feature = "dim3")]
    let at = Transform::from_xyz(center.x, center.y, field.min.z);
    commands.spawn((
        Floor,
        Name::new("field"),
        MeshOn::from(paint.mesh(Rectangle::new(size.x, size.y))),
        paint.lit(FIELD),
        at,
    ));
}

/// Walls and obstacles, filled from their collider's shape (drawn by an entity of their own,
/// so the bodies' transforms stay untouched).
fn draw_fixed_bodies(mut commands: Commands, bodies: UndrawnBodies, mut paint: Paint) {
    for (entity, collider, transform, is_wall) in &bodies {
        commands.entity(entity).insert(Drawn);
        // In space the walls would box the scene in: they are wire frames (`outline_walls`).
        if cfg!(feature = "dim3") && is_wall {
            continue;
        }
        let Some(mesh) = body_mesh(collider, &mut paint) else { continue };
        let color = if is_wall { WALL } else { OBSTACLE };
        let mut at = *transform;
        at.translation = drawn_at(crate::dim::position(at.translation), OBSTACLE_DEPTH);
        commands.spawn((
            BodyShape(entity),
            Name::new(if is_wall { "wall shape" } else { "obstacle shape" }),
            MeshOn::from(mesh),
            paint.lit(color),
            at,
        ));
    }
}

/// Walls in space, as wire frames in the wall colour: the world's six faces, filled, would
/// hide what they enclose.
#[cfg(feature = "dim3")]
fn outline_walls(
    mut gizmos: Gizmos<crate::debug::SwarmGizmos>,
    walls: Query<(&Collider, &GlobalTransform), With<Wall>>,
) {
    for (collider, at) in &walls {
        crate::debug::outline_body(&mut gizmos, collider, at, WALL.to_srgba());
    }
}

#[cfg(not(feature = "dim3"))]
const OBSTACLE_DEPTH: f32 = Z_OBSTACLE;
#[cfg(feature = "dim3")]
const OBSTACLE_DEPTH: f32 = 0.0;

/// A body's filled shape: in the plane balls, boxes and convex polygons; in space balls,
/// boxes and cylinders (other shapes are not drawn).
fn body_mesh(collider: &Collider, paint: &mut Paint) -> Option<Handle<Mesh>> {
    Some(match collider.as_unscaled_typed_shape() {
        ColliderView::Ball(ball) => paint.disc(ball.radius()),
        #[cfg(not(feature = "dim3"))]
        ColliderView::Cuboid(cuboid) => {
            let half = cuboid.half_extents();
            paint.mesh(Rectangle::new(2.0 * half.x, 2.0 * half.y))
        }
        #[cfg(not(feature = "dim3"))]
        ColliderView::ConvexPolygon(polygon) => {
            let points: Vec<Vec2> = polygon.points().collect();
            let center = points.iter().copied().sum::<Vec2>() / points.len().max(1) as f32;
            paint.mesh(fan_mesh(center, &points))
        }
        #[cfg(feature = "dim3")]
        ColliderView::Cuboid(cuboid) => {
            let size = 2.0 * cuboid.half_extents();
            paint.mesh(Cuboid::new(size.x, size.y, size.z))
        }
        #[cfg(feature = "dim3")]
        ColliderView::Cylinder(cylinder) => {
            let height = 2.0 * cylinder.half_height();
            paint.mesh(Cylinder::new(cylinder.radius(), height).mesh().resolution(48))
        }
        _ => return None,
    })
}

/// A robot's shape of `radius`: a disc in the plane, a ball in space.
fn round_mesh(radius: f32) -> Mesh {
    #[cfg(not(feature = "dim3"))]
    return Circle::new(radius).mesh().resolution(48).into();
    #[cfg(feature = "dim3")]
    return Sphere::new(radius).mesh().uv(32, 16);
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
            let depth = at.translation.z;
            let translation = drawn_at(crate::dim::position(body.translation), depth);
            at.set_if_neq(Transform { translation, ..*body });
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
            MeshOn::from(paint.disc(robot.radius)),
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
                transform.translation = drawn_at(swarm.goal, GOAL_DEPTH);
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
            MeshOn::from(paint.mesh(fan_mesh(Vec2::ZERO, &points))),
            paint.material(colors.get(entity)),
            Transform::from_translation(drawn_at(swarm.goal, GOAL_DEPTH)),
        ));
    }
}

#[cfg(not(feature = "dim3"))]
const GOAL_DEPTH: f32 = Z_GOAL;
#[cfg(feature = "dim3")]
const GOAL_DEPTH: f32 = 0.0;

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
