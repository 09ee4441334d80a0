use crate::dim::{NaVect, Vect, to_na, to_vect, translation};
use bevy::prelude::*;

use super::{FormationTemplate, MemberOf, Robot, Swarm, Waypoints};
use crate::model::{Formation, SwarmControllers, assign_slots, formation_template};

/// A swarm to spawn from code: name, goal, controllers, robot and start positions.
///
/// ```
/// use bevy::prelude::*;
/// use bevy_fuzzy_swarm::prelude::*;
///
/// let mut world = World::new();
/// let swarm = world.spawn_swarm(
///     SwarmSpec::new("blue", Vec2::new(100.0, 900.0))
///         .with_robot(Robot { radius: 6.0, ..default() })
///         .with_positions((0..5).map(|i| Vec2::new(100.0 + 30.0 * i as f32, 100.0))),
/// );
/// assert_eq!(world.get::<SwarmMembers>(swarm).unwrap().robots().len(), 5);
/// ```
#[derive(Debug, Clone)]
pub struct SwarmSpec {
    /// The swarm's [`Name`].
    pub name: String,
    /// Its goal.
    pub goal: Vect,
    /// Its arrival radius.
    pub arrival_radius: f32,
    /// Its controllers.
    pub controllers: SwarmControllers,
    /// The robot every member is.
    pub robot: Robot,
    /// Start positions, one robot each, in joining order.
    pub positions: Vec<Vect>,
    /// Points to pass, in order, before the goal ([`Waypoints`]).
    pub waypoints: Vec<Vect>,
    /// The formation to hold ([`FormationTemplate`]), if any.
    pub formation: Option<Formation>,
}

impl SwarmSpec {
    /// A swarm with the crate's default robot and controllers and no robots yet.
    pub fn new(name: impl Into<String>, goal: Vect) -> Self {
        Self {
            name: name.into(),
            goal,
            arrival_radius: crate::defaults::ARRIVAL_RADIUS,
            controllers: SwarmControllers::default(),
            robot: Robot::default(),
            positions: Vec::new(),
            waypoints: Vec::new(),
            formation: None,
        }
    }

    /// Sets the formation to hold: the template is scaled to the swarm's desired distance
    /// and its points assigned to the start positions ([`assign_slots`]) when it spawns.
    pub fn with_formation(mut self, formation: Formation) -> Self {
        self.formation = Some(formation);
        self
    }

    /// Robot `i`'s template point, for a swarm with a formation and robots.
    fn template(&self) -> Option<FormationTemplate> {
        let formation = self.formation.as_ref()?;
        let n = self.positions.len();
        let desired = self.controllers.internal.desired_distance;
        let template = formation_template(formation, n, desired);
        if n == 0 || template.len() != n {
            return None;
        }
        let at: Vec<NaVect> = self.positions.iter().map(|&p| to_na(p)).collect();
        let slots = assign_slots(&at, &template);
        Some(FormationTemplate(slots.iter().map(|&k| to_vect(template[k])).collect()))
    }

    /// Sets the points to pass, in order, before the goal.
    pub fn with_waypoints(mut self, waypoints: impl IntoIterator<Item = Vect>) -> Self {
        self.waypoints = waypoints.into_iter().collect();
        self
    }

    /// Sets the start positions (one robot each).
    pub fn with_positions(mut self, positions: impl IntoIterator<Item = Vect>) -> Self {
        self.positions = positions.into_iter().collect();
        self
    }

    /// Sets the robot every member is.
    pub fn with_robot(mut self, robot: Robot) -> Self {
        self.robot = robot;
        self
    }

    /// Sets the controllers.
    pub fn with_controllers(mut self, controllers: SwarmControllers) -> Self {
        self.controllers = controllers;
        self
    }

    /// Sets the arrival radius.
    pub fn with_arrival_radius(mut self, arrival_radius: f32) -> Self {
        self.arrival_radius = arrival_radius;
        self
    }

    fn swarm(&self) -> (Swarm, Name, Waypoints) {
        let swarm = Swarm {
            goal: self.goal,
            arrival_radius: self.arrival_radius,
            controllers: self.controllers.clone(),
        };
        (swarm, Name::new(self.name.clone()), Waypoints(self.waypoints.iter().copied().collect()))
    }

    fn robot_at(&self, swarm: Entity, p: Vect) -> impl Bundle {
        (self.robot, MemberOf(swarm), Transform::from_translation(translation(p)))
    }
}

/// Spawns a [`SwarmSpec`]: the swarm entity, then its robots in order. Implemented for
/// [`World`] and [`Commands`].
pub trait SpawnSwarm {
    /// Spawns the swarm and its robots; returns the swarm entity.
    fn spawn_swarm(&mut self, spec: SwarmSpec) -> Entity;
}

impl SpawnSwarm for World {
    fn spawn_swarm(&mut self, spec: SwarmSpec) -> Entity {
        let swarm = self.spawn(spec.swarm()).id();
        if let Some(template) = spec.template() {
            self.entity_mut(swarm).insert(template);
        }
        for &p in &spec.positions {
            self.spawn(spec.robot_at(swarm, p));
        }
        self.flush();
        swarm
    }
}

impl SpawnSwarm for Commands<'_, '_> {
    fn spawn_swarm(&mut self, spec: SwarmSpec) -> Entity {
        let swarm = self.spawn(spec.swarm()).id();
        if let Some(template) = spec.template() {
            self.entity(swarm).insert(template);
        }
        for &p in &spec.positions {
            self.spawn(spec.robot_at(swarm, p));
        }
        swarm
    }
}
