//! From a [`SwarmScene`] back to a scene file with every default written out: the runner's
//! `scene.resolved.ron`, which loads as it is and resolves to the same scene.

use super::{
    ActuationSpec, AvoidanceSpec, ControllersSpec, GoalSpec, InternalSpec, NoiseSpec, PairSpec,
    RobotSpec, SceneFile, SensingSpec, SwarmFile, SwarmScene, WorldSpec,
};
use crate::model::SwarmControllers;
use crate::plugin::{Actuation, Robot};

impl SwarmScene {
    /// The scene as a file with every default filled in (the profile's robot, controllers,
    /// actuation, routing and walls, each swarm's colour and arrival radius, every fuzzy
    /// system as its table of peaks): parsed again it resolves to this scene, whatever the
    /// crate's defaults become.
    ///
    /// - Spawns stay as the file gave them (a `Random` layout is drawn from the seed again),
    ///   and so does `noise`.
    /// - The scene-level `robot` is the first swarm's; a swarm whose robot or controllers
    ///   differ from the scene's gives its own in full.
    /// - An imported (`Fis` / `Fll`) system is written as the table it was compiled to, which
    ///   is what evaluates: the file needs no controller file beside it.
    /// - A top speed of `f32::INFINITY` (the paper profile's robots) is left out, as the
    ///   profile gives it.
    pub fn to_file(&self) -> SceneFile {
        let first_robot = self.swarms.first().map(|s| s.robot).unwrap_or_default();
        let swarms = self
            .swarms
            .iter()
            .map(|s| SwarmFile {
                name: s.name.clone(),
                robots: s.positions.len(),
                spawn: s.spawn.clone(),
                goal: s.goal.into(),
                waypoints: s.waypoints.iter().map(|&p| p.into()).collect(),
                formation: s.formation.clone(),
                color: Some(format!("#{:02x}{:02x}{:02x}", s.color[0], s.color[1], s.color[2])),
                robot: if s.robot == first_robot { RobotSpec::default() } else { robot(&s.robot) },
                controllers: if s.controllers == self.controllers {
                    ControllersSpec {
                        goal: GoalSpec { arrival_radius: Some(s.arrival_radius), ..default() },
                        ..default()
                    }
                } else {
                    controllers(&s.controllers, Some(s.arrival_radius))
                },
            })
            .collect();
        SceneFile {
            name: self.name.clone(),
            description: self.description.clone(),
            world: WorldSpec { walls: Some(self.world.has_walls()), ..self.world },
            time: self.time,
            seed: self.seed,
            robot: robot(&first_robot),
            controllers: controllers(&self.controllers, None),
            swarms,
            obstacles: self.obstacles.clone(),
            controller: self.controller,
            profile: self.profile,
            actuation: self.actuation.map(|a| match a {
                Actuation::Tracking => ActuationSpec::Tracking,
                Actuation::Direct { gain } => ActuationSpec::Direct { gain },
                Actuation::Velocity => ActuationSpec::Velocity,
            }),
            routing: self.routing,
            noise: NoiseSpec {
                position: self.noise.position,
                velocity: self.noise.velocity,
                actuation: self.noise.actuation,
                start: self.start_jitter,
            },
            sensing: SensingSpec {
                swarm_range: limited(self.sensing.swarm_range),
                robot_range: limited(self.sensing.robot_range),
                obstacle_range: limited(self.sensing.obstacle_range),
            },
        }
    }

    /// [`to_file`](Self::to_file) as RON text, in the scene format (`scene.resolved.ron`).
    pub fn to_ron(&self) -> String {
        // As the scene parser reads them: `Some` left out, a variant's struct unwrapped
        // (`Orca(time_horizon: 2.0, ..)`).
        let extensions = ron::extensions::Extensions::IMPLICIT_SOME
            | ron::extensions::Extensions::UNWRAP_VARIANT_NEWTYPES;
        let config = ron::ser::PrettyConfig::new().extensions(extensions).compact_arrays(true);
        match ron::ser::to_string_pretty(&self.to_file(), config) {
            Ok(text) => text + "\n",
            // Every field of a scene file is plain data RON writes.
            Err(e) => unreachable!("a scene file did not serialize: {e}"),
        }
    }
}

fn default<T: Default>() -> T {
    T::default()
}

/// A sensing range as a scene writes it: left out where unlimited.
fn limited(range: f32) -> Option<f32> {
    range.is_finite().then_some(range)
}

/// Every field of `r` (an unlimited top speed left out: the profile gives it).
fn robot(r: &Robot) -> RobotSpec {
    RobotSpec {
        radius: Some(r.radius),
        mass: Some(r.mass),
        max_speed: r.max_speed.is_finite().then_some(r.max_speed),
        max_force: Some(r.max_force),
        response_time: Some(r.response_time),
    }
}

/// Every field of `c` (and the arrival radius, where given).
fn controllers(c: &SwarmControllers, arrival_radius: Option<f32>) -> ControllersSpec {
    let pair = Some(match c.avoidance.pair {
        None => PairSpec::Fixed,
        Some(p) => PairSpec::Scaled {
            swarm: Some(p.swarm),
            swarm_speed: Some(p.swarm_speed),
            robot: Some(p.robot),
            closing_time: Some(p.closing_time),
        },
    });
    ControllersSpec {
        internal: InternalSpec {
            desired_distance: Some(c.internal.desired_distance),
            sum: Some(c.internal.sum),
            normalize: None,
            sets: Some(c.internal.system.clone().into()),
        },
        goal: GoalSpec {
            arrival_radius,
            hold_at_goal: Some(c.goal.hold_at_goal),
            sets: Some(c.goal.system.clone().into()),
        },
        avoidance: AvoidanceSpec {
            safe_distance: Some(c.avoidance.safe_distance),
            pair,
            passing: Some(c.avoidance.passing),
            distance: Some(c.avoidance.distance),
            lookahead: None,
            sets: Some(c.avoidance.system.clone().into()),
        },
        obstacle: AvoidanceSpec {
            safe_distance: Some(c.obstacle.safe_distance),
            pair: None,
            passing: Some(c.obstacle.passing),
            distance: None,
            lookahead: Some(c.obstacle.lookahead),
            sets: Some(c.obstacle.system.clone().into()),
        },
    }
}
