//! The scene file format (the README's "Scene files"), as serde reads it. Every optional field defaults;
//! unknown fields are errors.

use serde::{Deserialize, Serialize};

#[cfg(feature = "dim3")]
use super::space::{ObstacleSpec, Spawn};
use crate::dim::Coords;
use crate::fuzzy::FuzzySpec;
use crate::model::{Formation, PairSum, Passing, SwarmGap};
use crate::plugin::Steering;

/// A scene file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// Scene name.
    pub name: String,
    /// What the scene shows, and its expected verdict when it is not a pass.
    #[serde(default)]
    pub description: String,
    /// The field.
    #[serde(default)]
    pub world: WorldSpec,
    /// Time stepping.
    #[serde(default)]
    pub time: TimeSpec,
    /// Drives every random choice.
    #[serde(default)]
    pub seed: u64,
    /// Robot parameters for every swarm (field by field over the defaults).
    #[serde(default)]
    pub robot: RobotSpec,
    /// Controllers for every swarm (field by field over the defaults).
    #[serde(default)]
    pub controllers: ControllersSpec,
    /// The swarms.
    pub swarms: Vec<SwarmFile>,
    /// Fixed obstacles.
    #[serde(default)]
    pub obstacles: Vec<ObstacleSpec>,
    /// What steers the robots around each other: `Fuzzy` (default), `Orca(..)` or
    /// `GoalOnly`.
    #[serde(default)]
    pub controller: Steering,
    /// Which model the defaults are: `Crate` (the tuned one, default) or `Paper` (the paper's
    /// form: `docs/MODEL.md`, "Departures from the paper"). Fields the scene sets override it.
    #[serde(default)]
    pub profile: Profile,
    /// How the commanded velocity moves a robot: `Tracking`, `Direct(gain: ..)` or
    /// `Velocity` (the profile's when left out: `Tracking`, or `Velocity` for `Paper`).
    #[serde(default)]
    pub actuation: Option<ActuationSpec>,
    /// Plan routes round obstacles (the profile's when left out: on, off for `Paper`).
    #[serde(default)]
    pub routing: Option<bool>,
    /// Robots that are not ideal: errors on what they perceive and do, drawn from `seed`
    /// (every σ 0 when left out: ideal robots).
    #[serde(default)]
    pub noise: NoiseSpec,
    /// How far robots sense the other swarms, their swarm-mates and the obstacles (unlimited
    /// when left out).
    #[serde(default)]
    pub sensing: SensingSpec,
}

/// A scene's `sensing: (swarm_range: R, robot_range: q, obstacle_range: r)`: each unlimited
/// when left out. See [`Sensing`](crate::plugin::Sensing) for what each limits.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensingSpec {
    /// The largest gap between two swarms' covering discs at which one reacts to the other.
    pub swarm_range: Option<f32>,
    /// The largest distance from a robot to a swarm-mate (or, under ORCA, any robot) it senses.
    pub robot_range: Option<f32>,
    /// The largest gap from a robot's body to an obstacle it senses.
    pub obstacle_range: Option<f32>,
}

/// A scene's `noise: (position: σ, velocity: σ, actuation: σ, start: radius)`: each field 0
/// when left out. See [`Noise`](crate::plugin::Noise) for what the first three perturb.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NoiseSpec {
    /// σ of each robot's perceived position, units.
    pub position: f32,
    /// σ of each robot's perceived velocity, units/s.
    pub velocity: f32,
    /// σ of what each robot's actuator delivers, units/s on each axis.
    pub actuation: f32,
    /// Each robot's start position is moved by up to this far, uniformly over the disc, from
    /// where the spawn layout puts it (no overlap check: keep it under half the spacing).
    pub start: f32,
}

/// The model a scene's defaults come from.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Profile {
    /// The crate's tuned defaults.
    #[default]
    Crate,
    /// The paper's form: eq. 7 summed, one `d*` for every pair, eq. 14 as printed, the
    /// velocity set to the command (eq. 2) with no top speed unless the scene's robots have one
    /// (eq. 3 has no clamp), every robot pulled by its own goal distance at all times, no
    /// walls, obstacle force or routing.
    Paper,
}

impl Profile {
    /// Its name in reports and on the command line: `crate` or `paper`.
    pub fn name(self) -> &'static str {
        match self {
            Profile::Crate => "crate",
            Profile::Paper => "paper",
        }
    }

    /// The profile of that [`name`](Self::name), if any.
    pub fn from_name(name: &str) -> Option<Profile> {
        [Profile::Crate, Profile::Paper].into_iter().find(|p| p.name() == name)
    }
}

/// A scene's `actuation` ([`Actuation`](crate::plugin::Actuation)).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum ActuationSpec {
    /// Force tracking the commanded velocity with the robot's response time and force cap.
    Tracking,
    /// Force proportional to the commanded velocity.
    Direct {
        /// Force per unit of commanded velocity.
        gain: f32,
    },
    /// The commanded velocity set on the body each step (eq. 2's `v = f`).
    Velocity,
}

/// The field: `size` (width, height; in 3-D width, depth, height) with the origin at the
/// lower-left (bottom) corner.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WorldSpec {
    /// Width and height (`(x, y, z)` extents in 3-D).
    pub size: Coords,
    /// Adds the four bounds as walls (in 3-D the six faces, ground and ceiling included;
    /// left out: the profile's, on for `Crate`, off for `Paper`; a resolved scene always
    /// says).
    pub walls: Option<bool>,
}

impl Default for WorldSpec {
    fn default() -> Self {
        #[cfg(not(feature = "dim3"))]
        let size = (1200.0, 1200.0);
        #[cfg(feature = "dim3")]
        let size = (1200.0, 1200.0, 1200.0);
        Self { size, walls: None }
    }
}

impl WorldSpec {
    /// Whether the world has walls (the crate's default, on, where unsaid).
    pub fn has_walls(&self) -> bool {
        self.walls.unwrap_or(true)
    }
}

/// Time stepping and recording.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TimeSpec {
    /// Seconds per physics step.
    pub dt: f32,
    /// Rapier substeps per step.
    pub substeps: usize,
    /// Simulated seconds to run.
    pub duration: f32,
    /// Settling time: formation distortion is measured against the shape at this time.
    pub settle: f32,
    /// Trajectories are recorded every this many steps.
    pub record_every: usize,
}

impl Default for TimeSpec {
    fn default() -> Self {
        Self { dt: 0.02, substeps: 1, duration: 120.0, settle: 5.0, record_every: 10 }
    }
}

/// Robot parameters; each omitted field keeps the value below it (swarm over scene over
/// the crate's defaults).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RobotSpec {
    /// Disc radius.
    pub radius: Option<f32>,
    /// Mass.
    pub mass: Option<f32>,
    /// Speed limit of the commanded velocity.
    pub max_speed: Option<f32>,
    /// Actuator force limit.
    pub max_force: Option<f32>,
    /// Tracking time constant `τ`.
    pub response_time: Option<f32>,
}

/// Controller overrides, system by system and field by field.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControllersSpec {
    /// Formation keeping.
    pub internal: InternalSpec,
    /// Goal attraction.
    pub goal: GoalSpec,
    /// Inter-swarm avoidance.
    pub avoidance: AvoidanceSpec,
    /// Obstacle avoidance (same fields as `avoidance`).
    pub obstacle: AvoidanceSpec,
}

/// Internal-force overrides.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct InternalSpec {
    /// `σ*`.
    pub desired_distance: Option<f32>,
    /// How the pair forces add up (`Sum`, `Mean` or `MeanAttraction`).
    pub sum: Option<PairSum>,
    /// The older spelling of `sum`: `true` is `Mean`, `false` is `Sum`.
    pub normalize: Option<bool>,
    /// `F_int`.
    pub sets: Option<FuzzySpec>,
}

/// Goal-force overrides.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GoalSpec {
    /// Arrival radius.
    pub arrival_radius: Option<f32>,
    /// After arrival every robot takes the swarm's goal force at its centroid, so the swarm
    /// parks as one (`false`: each robot keeps its own goal distance, as the paper's law).
    pub hold_at_goal: Option<bool>,
    /// `F_goal`.
    pub sets: Option<FuzzySpec>,
}

/// Avoidance overrides (inter-swarm and obstacle).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AvoidanceSpec {
    /// `d*` (between swarms' discs) or `d*_obs` (between a robot and an obstacle). Given
    /// without `pair`, it is every pair's `d*` (the paper's rule, `pair: Fixed`).
    pub safe_distance: Option<f32>,
    /// Between swarms only: `Fixed` (one `d*` for every pair) or `Scaled(swarm: …,
    /// swarm_speed: …, robot: …, closing_time: …)` (a `d*_ij` for each pair, the default;
    /// fields left out keep theirs).
    pub pair: Option<PairSpec>,
    /// Passing side.
    pub passing: Option<Passing>,
    /// Between swarms only: how their distance is measured, `CoveringDiscs` (the gap
    /// between the discs covering their robots, the default) or `Printed` (eq. 14 as the
    /// paper prints it, `σ − (R_i − R_j)`).
    pub distance: Option<SwarmGap>,
    /// Obstacles only: how many seconds ahead a moving obstacle is seen (its gap is taken as
    /// shrunk by how far it closes in that time).
    pub lookahead: Option<f32>,
    /// `F_av` or `F_obs`.
    pub sets: Option<FuzzySpec>,
}

/// How a scene sets the safe distance of each pair of swarms
/// ([`PairDistance`](crate::model::PairDistance)).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum PairSpec {
    /// `safe_distance` for every pair, as in the paper.
    Fixed,
    /// Scaled to the pair; a field left out keeps its default.
    Scaled {
        /// Times the sum of the swarms' covering radii.
        #[serde(default)]
        swarm: Option<f32>,
        /// The closing speed from which the swarms' term counts in full.
        #[serde(default)]
        swarm_speed: Option<f32>,
        /// Times the sum of their robots' radii.
        #[serde(default)]
        robot: Option<f32>,
        /// Seconds of closing speed.
        #[serde(default)]
        closing_time: Option<f32>,
    },
}

/// One swarm of a scene file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SwarmFile {
    /// Unique name.
    pub name: String,
    /// Number of robots.
    pub robots: usize,
    /// Start layout.
    pub spawn: Spawn,
    /// Goal position.
    pub goal: Coords,
    /// Points to pass, in order, before the goal.
    #[serde(default)]
    pub waypoints: Vec<Coords>,
    /// A shape to hold (`Ring`, `Line(angle: a)`, `Wedge(angle: a)`, `Lattice`,
    /// `Points([(x, y), …])`).
    #[serde(default)]
    pub formation: Option<Formation>,
    /// Colour, `"#rrggbb"`.
    #[serde(default)]
    pub color: Option<String>,
    /// Robot overrides for this swarm.
    #[serde(default)]
    pub robot: RobotSpec,
    /// Controller overrides for this swarm.
    #[serde(default)]
    pub controllers: ControllersSpec,
}

/// Start layouts (the plane's; space's are `Grid`, `Ball`, `Random`, `Points`, `Plane`).
#[cfg(not(feature = "dim3"))]
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Spawn {
    /// A square-ish grid, row by row from the lower left.
    Grid {
        /// Centre of the grid.
        center: (f32, f32),
        /// Distance between neighbours.
        spacing: f32,
    },
    /// A deterministic sunflower (Vogel) disc.
    Disc {
        /// Centre.
        center: (f32, f32),
        /// Radius of the disc of robot centres.
        radius: f32,
    },
    /// Seeded random positions in a disc, no two closer than three radii.
    Random {
        /// Centre.
        center: (f32, f32),
        /// Radius of the disc of robot centres.
        radius: f32,
    },
    /// Explicit positions, one per robot.
    Points(Vec<(f32, f32)>),
}

/// An obstacle: fixed, or moving along a [`Motion`] (the plane's; space's are `Sphere`,
/// `Box` and `Cylinder`).
#[cfg(not(feature = "dim3"))]
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum ObstacleSpec {
    /// A disc.
    Circle {
        /// Centre.
        center: (f32, f32),
        /// Radius.
        radius: f32,
        /// How it moves (fixed when left out).
        #[serde(default, skip_serializing_if = "Motion::is_fixed")]
        motion: Motion,
    },
    /// A rectangle.
    Rect {
        /// Centre.
        center: (f32, f32),
        /// Width and height.
        size: (f32, f32),
        /// Rotation in degrees, counter-clockwise.
        #[serde(default)]
        angle: f32,
        /// How it moves (fixed when left out).
        #[serde(default, skip_serializing_if = "Motion::is_fixed")]
        motion: Motion,
    },
    /// A convex polygon, and how it moves (fixed when left out): `Polygon([..])` or
    /// `Polygon([..], Patrol(..))`.
    Polygon(Vec<(f32, f32)>, #[serde(default)] Motion),
}

#[cfg(not(feature = "dim3"))]
impl ObstacleSpec {
    /// How it moves.
    pub fn motion(&self) -> &Motion {
        match self {
            Self::Circle { motion, .. } | Self::Rect { motion, .. } | Self::Polygon(_, motion) => {
                motion
            }
        }
    }

    /// The point its [`Motion::Patrol`] moves: a circle's or rectangle's centre, a polygon's
    /// mean vertex.
    pub fn reference(&self) -> (f32, f32) {
        match self {
            Self::Circle { center, .. } | Self::Rect { center, .. } => *center,
            Self::Polygon(points, _) => {
                let n = points.len().max(1) as f32;
                let (x, y) = points.iter().fold((0.0, 0.0), |(x, y), p| (x + p.0, y + p.1));
                (x / n, y / n)
            }
        }
    }
}

/// How an obstacle moves.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Motion {
    /// It stays where it is (a fixed body).
    #[default]
    Fixed,
    /// A kinematic body whose reference point (a circle's or rectangle's centre, a polygon's
    /// mean vertex) goes from where the scene puts it through `points` in order and back to
    /// its start, round and round, at `speed` units a second
    /// ([`Patrol`](crate::plugin::Patrol)).
    Patrol {
        /// The corners of its loop after its start.
        points: Vec<Coords>,
        /// Units a second along the loop.
        speed: f32,
    },
}

impl Motion {
    /// Whether it is [`Motion::Fixed`].
    pub fn is_fixed(&self) -> bool {
        *self == Motion::Fixed
    }
}
