//! The scene format's shapes in space (`bevy_fuzzy_swarm3d`): start layouts, obstacles, and
//! what the resolver and the spawner need of them. The plane's are in `format.rs`,
//! `layout.rs` and `spawn.rs`; the rest of the format is shared (docs/scene-format.md,
//! "Scenes in 3-D").

use bevy::math::{EulerRot, Quat, Vec3};
use bevy::prelude::Transform;
use bevy_rapier3d::prelude::Collider;
use serde::{Deserialize, Serialize};

use super::format::Motion;
use super::resolve::Checker;
use super::spawn::StaticPart;
use super::{SplitMix64, SwarmScene};
use crate::dim::Coords;

/// Start layouts in space.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Spawn {
    /// A cubic lattice, layer by layer from the bottom, row by row from the lower left.
    Grid {
        /// Centre of the lattice.
        center: Coords,
        /// Distance between neighbours.
        spacing: f32,
    },
    /// A deterministic ball: a spherical Fibonacci spiral filled shell by shell.
    Ball {
        /// Centre.
        center: Coords,
        /// Radius of the ball of robot centres.
        radius: f32,
    },
    /// Seeded random positions in a ball, no two closer than three radii.
    Random {
        /// Centre.
        center: Coords,
        /// Radius of the ball of robot centres.
        radius: f32,
    },
    /// Explicit positions, one per robot.
    Points(Vec<Coords>),
    /// A layer of drones: a square grid in the plane through `center` across `normal`.
    Plane {
        /// Centre of the layer.
        center: Coords,
        /// Distance between neighbours.
        spacing: f32,
        /// The layer's normal (`(0, 0, 1)`: a horizontal layer).
        normal: Coords,
    },
}

/// An obstacle in space: fixed, or moving along a [`Motion`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum ObstacleSpec {
    /// A ball.
    Sphere {
        /// Centre.
        center: Coords,
        /// Radius.
        radius: f32,
        /// How it moves (fixed when left out).
        #[serde(default, skip_serializing_if = "Motion::is_fixed")]
        motion: Motion,
    },
    /// A box.
    Box {
        /// Centre.
        center: Coords,
        /// Its extents along x, y and z before it is turned.
        size: Coords,
        /// Yaw (about z), pitch (about y) and roll (about x), degrees, applied in that order.
        #[serde(default)]
        rotation: Coords,
        /// How it moves (fixed when left out).
        #[serde(default, skip_serializing_if = "Motion::is_fixed")]
        motion: Motion,
    },
    /// An upright cylinder (a tower): its axis along z through `center`, its middle.
    Cylinder {
        /// Centre of its axis.
        center: Coords,
        /// Radius.
        radius: f32,
        /// Height along z.
        height: f32,
        /// How it moves (fixed when left out).
        #[serde(default, skip_serializing_if = "Motion::is_fixed")]
        motion: Motion,
    },
}

impl ObstacleSpec {
    /// How it moves.
    pub fn motion(&self) -> &Motion {
        match self {
            Self::Sphere { motion, .. }
            | Self::Box { motion, .. }
            | Self::Cylinder { motion, .. } => motion,
        }
    }

    /// The point its [`Motion::Patrol`] moves: its centre.
    pub fn reference(&self) -> Coords {
        match self {
            Self::Sphere { center, .. }
            | Self::Box { center, .. }
            | Self::Cylinder { center, .. } => *center,
        }
    }

    /// A box's turn from its `rotation: (yaw, pitch, roll)` in degrees: yaw about z, then
    /// pitch about y, then roll about x.
    pub fn turn(rotation: Coords) -> Quat {
        let (yaw, pitch, roll) = rotation;
        Quat::from_euler(EulerRot::ZYX, yaw.to_radians(), pitch.to_radians(), roll.to_radians())
    }

    /// The signed distance from `p` to its surface (negative inside), where the scene puts
    /// it.
    pub(crate) fn gap(&self, p: Vec3) -> f32 {
        match *self {
            Self::Sphere { center, radius, .. } => p.distance(Vec3::from(center)) - radius,
            Self::Box { center, size, rotation, .. } => {
                let local = Self::turn(rotation).inverse() * (p - Vec3::from(center));
                let q = local.abs() - Vec3::from(size) / 2.0;
                q.max(Vec3::ZERO).length() + q.max_element().min(0.0)
            }
            Self::Cylinder { center, radius, height, .. } => {
                let d = p - Vec3::from(center);
                let q =
                    bevy::math::Vec2::new(d.truncate().length() - radius, d.z.abs() - height / 2.0);
                q.max(bevy::math::Vec2::ZERO).length() + q.max_element().min(0.0)
            }
        }
    }

    /// Its collider and pose.
    fn body(&self) -> (Collider, Transform) {
        match *self {
            Self::Sphere { center, radius, .. } => {
                (Collider::ball(radius), Transform::from_translation(center.into()))
            }
            Self::Box { center, size, rotation, .. } => (
                Collider::cuboid(size.0 / 2.0, size.1 / 2.0, size.2 / 2.0),
                Transform::from_translation(center.into()).with_rotation(Self::turn(rotation)),
            ),
            // Rapier's cylinders stand along y: a quarter turn about x stands it along z.
            Self::Cylinder { center, radius, height, .. } => (
                Collider::cylinder(height / 2.0, radius),
                Transform::from_translation(center.into())
                    .with_rotation(Quat::from_rotation_x(std::f32::consts::FRAC_PI_2)),
            ),
        }
    }
}

/// Start positions for `n` robots of radius `radius`, or a sentence saying why they can't
/// be placed.
pub(crate) fn positions(
    spawn: &Spawn,
    n: usize,
    radius: f32,
    rng: &mut SplitMix64,
) -> Result<Vec<Vec3>, String> {
    match spawn {
        &Spawn::Grid { center, spacing } => {
            let side = (n as f64).cbrt().ceil().max(1.0) as usize;
            let rows = n.div_ceil(side).min(side);
            let layers = n.div_ceil(side * side);
            let span = Vec3::new((side - 1) as f32, (rows - 1) as f32, (layers - 1) as f32);
            let origin = Vec3::from(center) - span * spacing / 2.0;
            Ok((0..n)
                .map(|k| {
                    let at = Vec3::new(
                        (k % side) as f32,
                        (k / side % side) as f32,
                        (k / (side * side)) as f32,
                    );
                    origin + at * spacing
                })
                .collect())
        }
        &Spawn::Ball { center, radius: ball } => {
            // Evenly by volume: robot k at radius ∛((k + ½) / n) of the ball, along a
            // spherical Fibonacci spiral.
            Ok((0..n)
                .map(|k| {
                    let r = if n == 1 { 0.0 } else { ball * ((k as f32 + 0.5) / n as f32).cbrt() };
                    Vec3::from(center) + spiral(k, n) * r
                })
                .collect())
        }
        &Spawn::Random { center, radius: ball } => {
            let min = 3.0 * radius;
            // Uniform in the ball: points of the cube round it, those outside it thrown away.
            let draw = || {
                let p = Vec3::new(rng.unit(), rng.unit(), rng.unit()) * 2.0 - Vec3::ONE;
                (p.length_squared() <= 1.0).then(|| Vec3::from(center) + p * ball)
            };
            super::place_apart(n, min, draw).ok_or_else(|| {
                format!(
                    "cannot place {n} robots at least {min} apart (three radii) in a ball of radius {ball}: \
                     make the ball larger"
                )
            })
        }
        Spawn::Points(points) => {
            if points.len() != n {
                return Err(format!("lists {} points for {n} robots", points.len()));
            }
            Ok(points.iter().map(|&p| Vec3::from(p)).collect())
        }
        &Spawn::Plane { center, spacing, normal } => {
            let normal = Vec3::from(normal).try_normalize().ok_or("has a zero normal")?;
            // The layer's axes: x and y for a horizontal layer, else turned with the normal.
            let turn = Quat::from_rotation_arc(Vec3::Z, normal);
            let side = (n as f64).sqrt().ceil().max(1.0) as usize;
            let rows = n.div_ceil(side);
            let origin =
                -bevy::math::Vec2::new((side - 1) as f32, (rows - 1) as f32) * spacing / 2.0;
            Ok((0..n)
                .map(|k| {
                    let at = origin
                        + bevy::math::Vec2::new((k % side) as f32, (k / side) as f32) * spacing;
                    Vec3::from(center) + turn * at.extend(0.0)
                })
                .collect())
        }
    }
}

/// Point `k` of `n` of a spherical Fibonacci spiral on the unit sphere.
fn spiral(k: usize, n: usize) -> Vec3 {
    let golden = std::f32::consts::PI * (3.0 - 5.0f32.sqrt());
    let z = 1.0 - (2.0 * k as f32 + 1.0) / n as f32;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let a = k as f32 * golden;
    Vec3::new(r * a.cos(), r * a.sin(), z)
}

/// The spawn's numbers are finite and its sizes positive (problems go to `ck`); whether
/// its positions can be computed.
pub(crate) fn check_spawn(
    spawn: &Spawn,
    anchor: Option<&str>,
    prefix: &str,
    ck: &mut Checker,
) -> bool {
    let centred = |ck: &mut Checker, center: Coords, key: &str, size: f32| {
        ck.finite(
            anchor,
            &format!("{prefix}spawn.center"),
            "center",
            &Vec3::from(center).to_array(),
        );
        ck.positive(anchor, &format!("{prefix}spawn.{key}"), key, size);
        size.is_finite() && size > 0.0 && Vec3::from(center).is_finite()
    };
    match spawn {
        &Spawn::Grid { center, spacing } => centred(ck, center, "spacing", spacing),
        &Spawn::Ball { center, radius } | &Spawn::Random { center, radius } => {
            centred(ck, center, "radius", radius)
        }
        &Spawn::Plane { center, spacing, normal } => {
            let ok = centred(ck, center, "spacing", spacing);
            let n = Vec3::from(normal);
            ck.finite(anchor, &format!("{prefix}spawn.normal"), "normal", &n.to_array());
            if n.is_finite() && n.length_squared() == 0.0 {
                ck.problem(
                    anchor,
                    "normal",
                    format!("{prefix}spawn.normal"),
                    "must not be (0, 0, 0)".into(),
                );
            }
            ok && n.is_finite() && n.length_squared() > 0.0
        }
        Spawn::Points(points) => {
            let flat: Vec<f32> = points.iter().flat_map(|&p| Vec3::from(p).to_array()).collect();
            ck.finite(anchor, &format!("{prefix}spawn"), "Points", &flat);
            flat.iter().all(|v| v.is_finite())
        }
    }
}

/// The obstacles' numbers are finite and their sizes positive.
pub(crate) fn check_obstacles(obstacles: &[ObstacleSpec], ck: &mut Checker) {
    let mut patrols = 0;
    for (i, obstacle) in obstacles.iter().enumerate() {
        let path = format!("obstacles[{i}]");
        match obstacle {
            ObstacleSpec::Sphere { center, radius, .. } => {
                ck.finite(None, &path, "obstacles", &Vec3::from(*center).to_array());
                ck.positive(None, &format!("{path}.radius"), "obstacles", *radius);
            }
            ObstacleSpec::Box { center, size, rotation, .. } => {
                ck.finite(None, &path, "obstacles", &Vec3::from(*center).to_array());
                ck.finite(
                    None,
                    &format!("{path}.rotation"),
                    "obstacles",
                    &Vec3::from(*rotation).to_array(),
                );
                for s in Vec3::from(*size).to_array() {
                    ck.positive(None, &format!("{path}.size"), "obstacles", s);
                }
            }
            ObstacleSpec::Cylinder { center, radius, height, .. } => {
                ck.finite(None, &path, "obstacles", &Vec3::from(*center).to_array());
                ck.positive(None, &format!("{path}.radius"), "obstacles", *radius);
                ck.positive(None, &format!("{path}.height"), "obstacles", *height);
            }
        }
        if let Motion::Patrol { points, speed } = obstacle.motion() {
            super::resolve::check_patrol(points, *speed, &format!("{path}.motion"), patrols, ck);
            patrols += 1;
        }
    }
}

/// Thickness of the wall boxes laid just outside the field.
const WALL_THICKNESS: f32 = 50.0;

/// The scene's walls (the six faces of its box, ground and ceiling included, when it has
/// them) and obstacles, shifted by `offset`.
pub(crate) fn static_parts(scene: &SwarmScene, offset: Vec3) -> Vec<StaticPart> {
    let mut parts = Vec::new();
    let size = Vec3::from(scene.world.size);
    if scene.world.has_walls() {
        let t = WALL_THICKNESS;
        for axis in 0..3 {
            // A slab across `axis` just outside each end, overlapping at the edges.
            let mut half = size / 2.0 + Vec3::splat(t);
            half[axis] = t / 2.0;
            for end in [-t / 2.0, size[axis] + t / 2.0] {
                let mut center = size / 2.0;
                center[axis] = end;
                let collider = Collider::cuboid(half.x, half.y, half.z);
                let transform = Transform::from_translation(center + offset);
                parts.push(StaticPart::new(true, collider, transform, None));
            }
        }
    }
    for obstacle in &scene.obstacles {
        let patrol = super::spawn::patrol_of(obstacle.motion(), obstacle.reference(), offset);
        let (collider, transform) = obstacle.body();
        let transform = Transform { translation: transform.translation + offset, ..transform };
        parts.push(StaticPart::new(false, collider, transform, patrol));
    }
    parts
}
