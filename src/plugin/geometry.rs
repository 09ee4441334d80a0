//! The `Geometry` set: each swarm's robots gathered once a step, its centroid and radius
//! (eq. 10–12), arrival, CCD for fast robots, and edited controllers rebuilt.

use crate::dim::rapier::prelude::*;
use crate::dim::{NaVect, Vect, position, to_na, to_vect};
use bevy::prelude::*;

use super::obstacles::StaticShape;
use super::{
    FormationTemplate, MemberOf, Robot, Swarm, SwarmClock, SwarmMembers, SwarmState, SwarmSystems,
    WaypointReached, Waypoints,
};
use crate::model::{self, SwarmDisc};

/// A swarm's centroid came within its arrival radius of its goal: written as a message and
/// triggered as an entity event on the swarm (for observers, `app.add_observer` or
/// `commands.entity(swarm).observe`). Once per goal: moving the goal re-arms it.
#[derive(Message, EntityEvent, Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serialize", derive(serde::Serialize, serde::Deserialize))]
pub struct SwarmArrived {
    /// The swarm entity.
    #[event_target]
    pub swarm: Entity,
    /// The step after which it had arrived.
    pub step: u64,
    /// Simulated time of arrival.
    pub time: f32,
}

/// Every swarm's robots as [`update_geometry`] gathered them this step, by swarm entity:
/// [`compute_forces`] reads them instead of gathering every robot again.
#[derive(Resource, Default)]
pub(crate) struct GatheredSwarms {
    /// Sorted by entity; the first `len` slots are this step's (the rest are kept buffers).
    swarms: Vec<(Entity, GatheredRobots)>,
    len: usize,
}

impl GatheredSwarms {
    /// This step's swarms, in entity order, with their robots.
    pub(super) fn this_step(&self) -> &[(Entity, GatheredRobots)] {
        &self.swarms[..self.len]
    }
}

/// One swarm's robots (in joining order) with what the forces read of them.
#[derive(Default)]
pub(super) struct GatheredRobots {
    pub(super) entities: Vec<Entity>,
    pub(super) positions: Vec<NaVect>,
    /// Each robot's radius and top speed.
    pub(super) bodies: Vec<(f32, f32)>,
    pub(super) reach: Reach,
}

impl GatheredRobots {
    fn clear(&mut self) {
        self.entities.clear();
        self.positions.clear();
        self.bodies.clear();
        self.reach = Reach::default();
    }

    fn push(&mut self, entity: Entity, p: Vect, robot: &Robot) {
        self.entities.push(entity);
        self.reach.add(p, robot.radius);
        self.positions.push(to_na(p));
        self.bodies.push((robot.radius, robot.max_speed));
    }
}

/// Where a swarm's robots are: the bounding box of their finite positions and their largest
/// radius (NaN if one is NaN).
#[derive(Clone, Copy)]
pub(super) struct Reach {
    lo: Vect,
    hi: Vect,
    radius: f32,
}

impl Default for Reach {
    fn default() -> Self {
        Self { lo: Vect::INFINITY, hi: Vect::NEG_INFINITY, radius: 0.0 }
    }
}

impl Reach {
    fn add(&mut self, p: Vect, radius: f32) {
        if p.is_finite() {
            (self.lo, self.hi) = (self.lo.min(p), self.hi.max(p));
        }
        if radius.is_nan() || radius > self.radius {
            self.radius = radius;
        }
    }

    /// Whether a robot of the swarm may feel `shape` within `reach`. Where this says no,
    /// [`obstacle_force_on`] skips the shape for every robot, so leaving it out changes no
    /// bit: its box test `box_distance(p) − r ≥ reach` holds whenever this one does, with
    /// [`StaticShape::box_gap`] of the swarm's box (at most `box_distance(p)`) and `r` the
    /// largest radius. (Robots with a non-finite position get no obstacle force.)
    pub(super) fn may_feel(&self, shape: &StaticShape, reach: f32) -> bool {
        let gap = shape.box_gap(self.lo, self.hi);
        // Felt unless surely beyond reach (a NaN keeps the shape).
        (gap - self.radius).partial_cmp(&reach).is_none_or(|o| o.is_lt())
    }
}

/// Gives continuous collision detection to robots fast enough to cross half their radius in
/// one step, so they cannot tunnel through each other or a wall.
pub(crate) fn enable_ccd_for_fast_robots(
    mut commands: Commands,
    robots: Query<(Entity, &Robot), Added<Robot>>,
    timestep: Res<TimestepMode>,
) {
    let dt = super::step_dt(&timestep);
    for (entity, robot) in &robots {
        if robot.max_speed * dt > 0.5 * robot.radius {
            commands.entity(entity).insert(Ccd::enabled());
        }
    }
}

/// Swarm geometry (eq. 10–12) and arrival (re-armed when the goal moves).
pub(crate) fn update_geometry(
    mut swarms: Query<(Entity, &Swarm, Option<&SwarmMembers>, &mut SwarmState, &Waypoints)>,
    robots: Query<(&Transform, &Robot, Option<&Velocity>), With<MemberOf>>,
    clock: Res<SwarmClock>,
    mut arrived: MessageWriter<SwarmArrived>,
    mut commands: Commands,
    mut gathered: ResMut<GatheredSwarms>,
) {
    let gathered = &mut *gathered;
    gathered.len = 0;
    for (entity, swarm, members, mut state, waypoints) in &mut swarms {
        if gathered.len == gathered.swarms.len() {
            gathered.swarms.push((entity, GatheredRobots::default()));
        }
        let (slot, robots_now) = &mut gathered.swarms[gathered.len];
        gathered.len += 1;
        *slot = entity;
        robots_now.clear();
        let mut robot_radius = 0.0f32;
        let mut velocity = Vect::ZERO;
        for &robot in members.map_or(&[][..], SwarmMembers::robots) {
            if let Ok((transform, r, v)) = robots.get(robot) {
                robots_now.push(robot, position(transform.translation), r);
                robot_radius = robot_radius.max(r.radius);
                velocity += v.map_or(Vect::ZERO, |v| v.linear);
            }
        }
        let positions = &robots_now.positions;
        let disc = SwarmDisc::new(positions, robot_radius);
        state.robots = positions.len();
        state.velocity = velocity / positions.len().max(1) as f32;
        state.avoidance = Vect::ZERO;
        state.robot_radius = robot_radius;
        (state.centroid, state.radius) =
            disc.map_or((swarm.goal, 0.0), |d| (to_vect(d.centroid), d.radius));
        if state.arrived_at.is_some() && state.arrival_goal != Some(swarm.goal) {
            // A new goal: the swarm travels again and arrives anew.
            state.arrived_at = None;
        }
        if state.arrived_at.is_none()
            && disc.is_some()
            && waypoints.0.is_empty()
            && state.centroid.distance(swarm.goal) <= swarm.arrival_radius
        {
            state.arrived_at = Some(clock.seconds());
            state.arrival_goal = Some(swarm.goal);
            let event = SwarmArrived { swarm: entity, step: clock.step, time: clock.seconds() };
            arrived.write(event);
            commands.trigger(event);
        }
    }
    gathered.swarms[..gathered.len].sort_unstable_by_key(|(e, _)| *e);
}

/// Rebuilds the evaluation tables of every fuzzy curve of a swarm whose [`Swarm`] changed
/// (an edit through reflection, an inspector, or the app's own code writing the curves'
/// `input` and `output` in place): see [`Peaks::refresh`](crate::fuzzy::Peaks::refresh). An
/// invalid edit is logged as an error and the curve keeps its last valid tables.
pub(crate) fn refresh_edited_controllers(mut swarms: Query<(&mut Swarm, &Name), Changed<Swarm>>) {
    for (mut swarm, name) in &mut swarms {
        // Written without marking the swarm changed again.
        let c = &mut swarm.bypass_change_detection().controllers;
        let curves = [
            ("internal", &mut c.internal.system),
            ("goal", &mut c.goal.system),
            ("avoidance", &mut c.avoidance.system),
            ("obstacle", &mut c.obstacle.system),
        ];
        for (what, curve) in curves {
            if let Err(e) = curve.refresh() {
                error!(
                    "swarm {name}: its edited {what} curve is not valid ({e}): keeping the last"
                );
            }
        }
    }
}

/// Passes the waypoints a swarm's centroid came within its arrival radius of (a
/// [`WaypointReached`] each) and aims the goal force at the next one, else the goal, with the
/// length of the way beyond it ([`SwarmState::aim`], [`SwarmState::beyond`]). Routes round
/// obstacles, where [`SwarmRoutingPlugin`](super::SwarmRoutingPlugin) runs, replace the aim.
pub(crate) fn follow_waypoints(
    mut swarms: Query<(Entity, &Swarm, &mut SwarmState, &mut Waypoints)>,
    clock: Res<SwarmClock>,
    mut reached: MessageWriter<WaypointReached>,
    mut commands: Commands,
) {
    for (entity, swarm, mut state, mut waypoints) in &mut swarms {
        if state.robots == 0 {
            state.aim = swarm.goal;
            state.beyond = 0.0;
            continue;
        }
        let centroid = state.centroid;
        while let Some(&point) = waypoints.0.front() {
            if centroid.distance(point) > swarm.arrival_radius {
                break;
            }
            waypoints.0.pop_front();
            let event = WaypointReached {
                swarm: entity,
                point,
                remaining: waypoints.0.len(),
                step: clock.step,
                time: clock.seconds(),
            };
            reached.write(event);
            commands.trigger(event);
        }
        (state.aim, state.beyond) = aim_along(waypoints.0.iter(), swarm.goal);
    }
}

/// The first of `points` (else `goal`) and the length of the way from it through the rest to
/// `goal`.
pub(super) fn aim_along<'a>(points: impl Iterator<Item = &'a Vect>, goal: Vect) -> (Vect, f32) {
    let mut ahead = points.copied().chain(std::iter::once(goal));
    let aim = ahead.next().expect("the goal is always ahead");
    let (mut beyond, mut last) = (0.0, aim);
    for p in ahead {
        beyond += last.distance(p);
        last = p;
    }
    (aim, beyond)
}

schedule_plugin!(
    /// Each swarm's geometry (eq. 10–12) and arrival, CCD for fast robots, edited controllers
    /// rebuilt: the `Geometry` set. Registers the swarm components.
    SwarmGeometryPlugin
);

impl Plugin for SwarmGeometryPlugin {
    fn build(&self, app: &mut App) {
        app.register_type::<Swarm>()
            .register_type::<model::SwarmControllers>()
            .register_type::<model::InternalController>()
            .register_type::<model::GoalController>()
            .register_type::<model::AvoidanceController>()
            .register_type::<model::ObstacleController>()
            .register_type::<model::PairSum>()
            .register_type::<model::Passing>()
            .register_type::<crate::fuzzy::Peaks>()
            .register_type::<SwarmState>()
            .register_type::<super::SwarmColor>()
            .register_type::<MemberOf>()
            .register_type::<SwarmMembers>()
            .register_type::<Robot>()
            .register_type::<super::RobotForces>()
            .register_type::<super::Wall>()
            .register_type::<super::Obstacle>()
            .register_type::<Waypoints>()
            .register_type::<FormationTemplate>()
            .init_resource::<GatheredSwarms>()
            .init_resource::<TimestepMode>()
            .add_message::<SwarmArrived>()
            .add_message::<WaypointReached>()
            .add_systems(
                self.schedule,
                (
                    refresh_edited_controllers,
                    enable_ccd_for_fast_robots,
                    update_geometry,
                    follow_waypoints,
                )
                    .chain()
                    .in_set(SwarmSystems::Geometry),
            );
    }
}

#[cfg(all(test, not(feature = "dim3")))]
mod tests {
    use super::*;
    use crate::dim::rapier::parry::math::Pose;
    use proptest::prelude::*;

    fn shape(mins: Vect, maxs: Vect) -> StaticShape {
        let pose = Pose::translation(0.0, 0.0);
        StaticShape {
            entity: Entity::PLACEHOLDER,
            pose,
            mins,
            maxs,
            wall: true,
            moving: false,
            velocity: Vect::ZERO,
        }
    }

    proptest! {
        /// Where a swarm may not feel a shape, no robot of it does: each robot's own box test
        /// (`obstacle_force_on`'s) skips it too, whatever the rounding.
        #[test]
        fn a_shape_a_swarm_may_not_feel_no_robot_feels(
            robots in prop::collection::vec(
                ((-1e4f32..1e4, -1e4f32..1e4), 0.0f32..20.0), 1..12),
            // The wall's near corner beyond the box's far corner by about reach + radius.
            off in (-0.5f32..0.5, -1e3f32..1e3),
            size in (0.0f32..500.0, 0.0f32..500.0),
            reach in 0.0f32..300.0,
        ) {
            let mut swarm = Reach::default();
            for &((x, y), r) in &robots {
                swarm.add(Vect::new(x, y), r);
            }
            let mins = Vect::new(swarm.hi.x + reach + swarm.radius + off.0, swarm.lo.y + off.1);
            let wall = shape(mins, mins + Vect::from(size));
            if !swarm.may_feel(&wall, reach) {
                for &((x, y), r) in &robots {
                    prop_assert!(wall.box_distance(Vect::new(x, y)) - r >= reach);
                }
            }
        }
    }

    #[test]
    fn a_swarm_feels_a_shape_within_reach_of_its_box_and_largest_robot() {
        let mut swarm = Reach::default();
        swarm.add(Vect::new(0.0, 0.0), 2.0);
        swarm.add(Vect::new(10.0, 0.0), 5.0);
        // A wall whose box begins 30 beyond the swarm's box: felt by a robot of radius 5
        // within a reach above 25, not at 25 (where the robot's own test skips it).
        let wall = shape(Vect::new(40.0, -100.0), Vect::new(50.0, 100.0));
        assert!(swarm.may_feel(&wall, 25.5));
        assert!(!swarm.may_feel(&wall, 25.0));
        assert!(!swarm.may_feel(&wall, 10.0));
        // Beyond the box's other side, across its width and diagonally.
        assert!(swarm.may_feel(&shape(Vect::new(-30.0, 0.0), Vect::new(-29.0, 1.0)), 25.5));
        assert!(!swarm.may_feel(&shape(Vect::new(-30.0, 0.0), Vect::new(-29.0, 1.0)), 24.0));
        let corner = shape(Vect::new(13.0, 4.0), Vect::new(20.0, 20.0));
        assert!(swarm.may_feel(&corner, 0.1) && !swarm.may_feel(&corner, 0.0));
        // A NaN radius or reach keeps every shape; non-finite positions are left out.
        let mut odd = swarm;
        odd.add(Vect::new(0.0, 0.0), f32::NAN);
        assert!(odd.may_feel(&wall, 1.0));
        assert!(swarm.may_feel(&wall, f32::NAN));
        let mut lost = Reach::default();
        lost.add(Vect::new(f32::NAN, 0.0), 1.0);
        lost.add(Vect::new(f32::INFINITY, 0.0), 1.0);
        assert!(!lost.may_feel(&wall, 1e9));
    }
}
