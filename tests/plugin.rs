//! Headless ECS tests of the plugin: forces on Rapier bodies and true contacts.

use bevy::prelude::*;
use bevy_fuzzy_swarm::fuzzy::Peaks;
use bevy_fuzzy_swarm::harness::SwarmTestApp;
use bevy_fuzzy_swarm::model;
use bevy_fuzzy_swarm::prelude::*;
use bevy_rapier2d::prelude::*;

const DT: f32 = 0.02;

/// A compact grid of `n` robots centred at `center`.
fn grid(center: Vec2, n: usize, spacing: f32) -> Vec<Vec2> {
    let side = (n as f32).sqrt().ceil() as usize;
    let offset = (side as f32 - 1.0) * spacing / 2.0;
    (0..n)
        .map(|k| center + Vec2::new((k % side) as f32, (k / side) as f32) * spacing - offset)
        .collect()
}

fn no_avoidance() -> SwarmControllers {
    let mut c = SwarmControllers::default();
    c.avoidance.system = Peaks::new(vec![-100.0, 0.0], vec![0.0, 0.0]).unwrap();
    c
}

/// Two swarms of nine that swap sides along y = 600.
fn head_on(controllers: SwarmControllers) -> (SwarmTestApp, Entity, Entity) {
    let mut sim = SwarmTestApp::new(DT);
    let west = sim.spawn_swarm(
        SwarmSpec::new("west", Vec2::new(1000.0, 600.0))
            .with_controllers(controllers.clone())
            .with_positions(grid(Vec2::new(200.0, 600.0), 9, 40.0)),
    );
    let east = sim.spawn_swarm(
        SwarmSpec::new("east", Vec2::new(200.0, 600.0))
            .with_controllers(controllers)
            .with_positions(grid(Vec2::new(1000.0, 600.0), 9, 40.0)),
    );
    (sim, west, east)
}

fn arrived(sim: &SwarmTestApp, swarm: Entity) -> bool {
    sim.state(swarm).arrived_at.is_some()
}

#[test]
fn head_on_swarms_with_avoidance_pass_without_contact_and_arrive() {
    let (mut sim, west, east) = head_on(SwarmControllers::default());
    sim.run((90.0 / DT) as usize);
    let ledger = sim.ledger();
    assert_eq!(ledger.counts.inter, 0, "episodes: {:?}", ledger.episodes);
    assert_eq!(ledger.counts.total(), 0, "episodes: {:?}", ledger.episodes);
    assert!(arrived(&sim, west) && arrived(&sim, east));
    let clearance = ledger.min_clearance.unwrap();
    assert!(clearance.value > 8.0, "min clearance {clearance:?}");
}

#[test]
fn head_on_swarms_without_avoidance_collide_and_every_episode_is_classified_by_its_pair() {
    let (mut sim, west, east) = head_on(no_avoidance());
    sim.run((40.0 / DT) as usize);
    let ledger = sim.ledger();
    assert!(ledger.counts.inter > 0);
    // Every episode is between robots (no walls or obstacles here), inter exactly when the
    // two robots belong to different swarms.
    for episode in &ledger.episodes {
        let pair = (episode.swarm, episode.other_swarm.expect("a robot pair"));
        let member = |r: Entity| sim.world().get::<MemberOf>(r).unwrap().0;
        assert_eq!((member(episode.robot), member(episode.other)), pair, "{episode:?}");
        match episode.kind {
            ContactKind::Inter => {
                assert!(pair == (west, east) || pair == (east, west), "{episode:?}")
            }
            ContactKind::Intra => assert_eq!(pair.0, pair.1, "{episode:?}"),
            _ => panic!("{episode:?}"),
        }
    }
    let inter = ledger.episodes.iter().filter(|e| e.kind == ContactKind::Inter).count();
    assert_eq!(inter as u32, ledger.counts.inter);
    assert_eq!(ledger.swarm_counts(west).inter, ledger.counts.inter);
    assert_eq!(ledger.swarm_counts(east).inter, ledger.counts.inter);
    assert!(ledger.min_clearance.unwrap().value <= 0.0);
}

/// Two robots of radius 8 in two force-free swarms, with Rapier's collision events on; the
/// first starts with `velocity`.
fn two_free_robots(
    a_at: Vec2,
    b_at: Vec2,
    velocity: Vec2,
    restitution: f32,
) -> (SwarmTestApp, Entity, Entity) {
    let mut sim = SwarmTestApp::with_plugin(
        DT,
        SwarmPlugins::default().with_actuation(Actuation::Direct { gain: 0.0 }),
    );
    let a = sim.spawn_swarm(SwarmSpec::new("a", a_at).with_positions([a_at]));
    let b = sim.spawn_swarm(SwarmSpec::new("b", b_at).with_positions([b_at]));
    let (ra, rb) = (sim.robots(a)[0], sim.robots(b)[0]);
    for robot in [ra, rb] {
        sim.world_mut().entity_mut(robot).insert((
            Restitution { coefficient: restitution, combine_rule: CoefficientCombineRule::Max },
            Friction { coefficient: 0.0, combine_rule: CoefficientCombineRule::Min },
            // Rapier's own events, which the near-miss test compares with.
            ActiveEvents::COLLISION_EVENTS,
        ));
    }
    sim.world_mut().get_mut::<Velocity>(ra).unwrap().linear = velocity;
    (sim, ra, rb)
}

/// Counts Rapier's own `Started` events, to show the near miss is one Rapier reports.
#[derive(Resource, Default)]
struct RapierStarted(usize);

fn count_started(mut events: MessageReader<CollisionEvent>, mut count: ResMut<RapierStarted>) {
    count.0 += events.read().filter(|e| matches!(e, CollisionEvent::Started(..))).count();
}

#[test]
fn fast_near_miss_reported_speculatively_by_rapier_is_not_a_contact() {
    // Robot a flies diagonally past b at 1,800 units/s (36 units a step). On its straight
    // path the centres would pass 17.6 apart (a gap of 1.6); one step starts 3 units before
    // the closest point, where the velocity, linearised along the normal, predicts a touch
    // within the step. With soft CCD Rapier keeps that speculative contact and raises
    // `Started`, but the discs never touch.
    let b = Vec2::new(200.0, 200.0);
    let along = Vec2::new(1.0, 1.0).normalize();
    let closest = b + Vec2::new(-1.0, 1.0).normalize() * 17.6;
    let (mut sim, ra, rb) =
        two_free_robots(closest - along * (3.0 + 36.0 * 4.0), b, along * 1800.0, 0.0);
    for robot in [ra, rb] {
        sim.world_mut().entity_mut(robot).insert(SoftCcd { prediction: 60.0 });
    }
    sim.app
        .init_resource::<RapierStarted>()
        .add_systems(PostUpdate, count_started.after(PhysicsSet::Writeback));
    let mut min_gap = f32::INFINITY;
    for _ in 0..10 {
        sim.step();
        min_gap = min_gap.min(sim.position(ra).distance(sim.position(rb)) - 16.0);
    }
    assert!(sim.world().resource::<RapierStarted>().0 > 0, "Rapier raised no Started event");
    assert!(min_gap > 0.5, "the discs came within {min_gap}");
    assert_eq!(sim.ledger().counts.total(), 0, "{:?}", sim.ledger().episodes);
    assert!(sim.ledger().episodes.is_empty());
    // The clearance saw the near miss: exactly the closest gap after any step.
    let clearance = sim.ledger().min_clearance.unwrap();
    assert!(clearance.exact && (clearance.value - min_gap).abs() < 1e-3, "{clearance:?}");
}

#[test]
fn real_touch_is_exactly_one_episode_with_start_and_end() {
    // a moves at 100 units/s towards b, 34 units of gap away: touch at t = 0.34 s.
    let (mut sim, ra, rb) =
        two_free_robots(Vec2::ZERO, Vec2::new(50.0, 0.0), Vec2::new(100.0, 0.0), 1.0);
    sim.run(60);
    let ledger = sim.ledger();
    assert_eq!(ledger.counts.inter, 1, "{:?}", ledger.episodes);
    assert_eq!(ledger.episodes.len(), 1);
    let episode = &ledger.episodes[0];
    assert_eq!((episode.robot, episode.other), (ra.min(rb), ra.max(rb)));
    // 34 units at 2 units a step: the post-step state of step 17 is the first in contact.
    assert_eq!(episode.start_step, 17, "{episode:?}");
    // Rapier's solver pushes them apart during step 18; after step 19 they are apart.
    assert_eq!(episode.end_step, Some(19), "{episode:?}");
    assert!((episode.start_time - episode.start_step as f32 * DT).abs() < 1e-4);
    // Elastic bounce: a stopped, b carries on.
    assert!(sim.velocity(rb).x > 90.0 && sim.velocity(ra).x.abs() < 10.0);
}

#[test]
fn a_compressed_swarm_spreads_to_its_desired_distance_without_intra_contact() {
    // Sixteen robots packed at 24 units (the desired distance is 40) 200 units from the
    // goal: the internal force must spread them while the goal force brings them home.
    let mut sim = SwarmTestApp::new(DT);
    let desired = SwarmControllers::default().internal.desired_distance;
    let goal = Vec2::new(600.0, 600.0);
    let swarm = sim.spawn_swarm(SwarmSpec::new("packed", goal).with_positions(grid(
        Vec2::new(300.0, 600.0),
        16,
        24.0,
    )));
    let nearest = |sim: &SwarmTestApp| -> f32 {
        let p: Vec<Vec2> = sim.robots(swarm).iter().map(|&r| sim.position(r)).collect();
        let sum: f32 = (0..p.len())
            .map(|i| {
                (0..p.len())
                    .filter(|&j| j != i)
                    .map(|j| p[i].distance(p[j]))
                    .fold(f32::MAX, f32::min)
            })
            .sum();
        sum / p.len() as f32
    };
    assert!(nearest(&sim) < 25.0);
    sim.run((60.0 / DT) as usize);
    assert_eq!(sim.ledger().counts.intra, 0, "{:?}", sim.ledger().episodes);
    assert!(arrived(&sim, swarm), "{:?}, spacing {}", sim.state(swarm), nearest(&sim));
    // It spread to about the desired distance (a swarm without internal force keeps its 24
    // units; one that averaged repulsion too settled near 29).
    let spacing = nearest(&sim);
    assert!(
        (0.9 * desired..=1.05 * desired).contains(&spacing),
        "mean nearest-neighbour distance {spacing}, desired {desired}"
    );
}

#[test]
fn robot_driven_into_wall_and_obstacle_gives_one_episode_each() {
    let mut sim = SwarmTestApp::new(DT);
    // Driven straight at them (the fuzzy controller would steer round them).
    sim.world_mut().insert_resource(Steering::GoalOnly);
    let wall = sim.spawn_wall(Vec2::new(300.0, 100.0), Vec2::new(20.0, 200.0));
    let obstacle = sim.spawn_circle_obstacle(Vec2::new(300.0, 500.0), 30.0);
    let to_wall = sim.spawn_swarm(
        SwarmSpec::new("to wall", Vec2::new(600.0, 100.0))
            .with_positions([Vec2::new(100.0, 100.0)]),
    );
    let to_obstacle = sim.spawn_swarm(
        SwarmSpec::new("to obstacle", Vec2::new(600.0, 500.0))
            .with_positions([Vec2::new(100.0, 500.0)]),
    );
    sim.run((20.0 / DT) as usize);
    let ledger = sim.ledger();
    assert_eq!(ledger.counts.wall, 1, "{:?}", ledger.episodes);
    assert_eq!(ledger.counts.obstacle, 1, "{:?}", ledger.episodes);
    assert_eq!(ledger.counts.total(), 2);
    let by_kind = |kind| ledger.episodes.iter().find(|e| e.kind == kind).unwrap();
    assert_eq!(by_kind(ContactKind::Wall).other, wall);
    assert_eq!(by_kind(ContactKind::Wall).swarm, to_wall);
    assert_eq!(by_kind(ContactKind::Obstacle).other, obstacle);
    assert_eq!(by_kind(ContactKind::Obstacle).swarm, to_obstacle);
    // Still pressed against them.
    assert_eq!(ledger.active().count(), 2);
    let active = sim.world().resource::<ActiveContacts>();
    assert_eq!(active.len(), 2);
    assert!(!active.is_empty());
    let pairs: Vec<_> = active.pairs().collect();
    for e in ledger.active() {
        assert!(pairs.contains(&(e.robot.min(e.other), e.robot.max(e.other))));
        assert!(active.episode(e.other, e.robot).is_some(), "either order");
    }
}

/// A robot that bounces elastically between two walls, a contact every few steps, with
/// `retention`; it asks Rapier for collision events, as a game that reads them would.
fn bouncing_robot(retention: EpisodeRetention) -> (SwarmTestApp, Entity) {
    let mut sim = SwarmTestApp::with_plugin(
        DT,
        SwarmPlugins::default().with_actuation(Actuation::Direct { gain: 0.0 }),
    );
    sim.world_mut().resource_mut::<ContactSettings>().retention = retention;
    sim.spawn_wall(Vec2::new(-10.0, 0.0), Vec2::new(20.0, 100.0));
    sim.spawn_wall(Vec2::new(110.0, 0.0), Vec2::new(20.0, 100.0));
    let swarm =
        sim.spawn_swarm(SwarmSpec::new("ball", Vec2::ZERO).with_positions([Vec2::new(50.0, 0.0)]));
    let robot = sim.robots(swarm)[0];
    sim.world_mut().entity_mut(robot).insert((
        Restitution { coefficient: 1.0, combine_rule: CoefficientCombineRule::Max },
        ActiveEvents::COLLISION_EVENTS,
    ));
    sim.world_mut().get_mut::<Velocity>(robot).unwrap().linear = Vec2::new(400.0, 0.0);
    (sim, robot)
}

#[test]
fn kept_episodes_follow_the_retention_and_the_counts_do_not() {
    let run = |retention| {
        let (mut sim, _) = bouncing_robot(retention);
        let mut most = 0;
        for _ in 0..3_000 {
            sim.step();
            most = most.max(sim.ledger().episodes.len());
        }
        (sim.ledger().clone(), most)
    };
    let (all, _) = run(EpisodeRetention::All);
    let (last, most_last) = run(EpisodeRetention::Last(5));
    let (ongoing, most_ongoing) = run(EpisodeRetention::Ongoing);
    assert!(all.episodes.len() > 200, "{} episodes", all.episodes.len());
    for (i, e) in all.episodes.iter().enumerate() {
        assert_eq!(e.id, i, "every episode kept: the id is the index");
    }
    for kept in [&last, &ongoing] {
        assert_eq!(kept.counts, all.counts);
        assert_eq!(kept.per_swarm, all.per_swarm);
        assert_eq!(kept.min_clearance, all.min_clearance);
        assert_eq!(kept.started(), all.episodes.len());
        for e in &kept.episodes {
            assert_eq!(kept.episode(e.id), Some(e));
            assert_eq!(all.episode(e.id), Some(e), "the same episode as with every one kept");
        }
    }
    // The last five to end, and the one going on (if any).
    let ended = |l: &ContactLedger| -> Vec<ContactEpisode> {
        l.episodes.iter().filter(|e| e.end_step.is_some()).cloned().collect()
    };
    let every_ended = ended(&all);
    assert_eq!(ended(&last), every_ended[every_ended.len() - 5..]);
    assert_eq!(last.active().count(), all.active().count());
    assert!(most_last <= 6, "{most_last} kept");
    assert!(ended(&ongoing).is_empty());
    assert_eq!(ongoing.active().collect::<Vec<_>>(), all.active().collect::<Vec<_>>());
    assert!(most_ongoing <= 1, "{most_ongoing} kept");
}

#[test]
fn twenty_thousand_steps_of_contacts_keep_message_and_plugin_buffers_flat() {
    let (mut sim, robot) = bouncing_robot(EpisodeRetention::All);
    let (mut max_messages, mut max_active) = (0, 0);
    // An independent count of the bounces: each one turns the velocity round.
    let (mut bounces, mut moving_right) = (0u32, true);
    for _ in 0..20_000 {
        sim.step();
        max_messages = max_messages.max(sim.world().resource::<Messages<CollisionEvent>>().len());
        max_active = max_active.max(sim.world().resource::<ActiveContacts>().len());
        let right = sim.velocity(robot).x > 0.0;
        bounces += u32::from(right != moving_right);
        moving_right = right;
    }
    // 84 units of free flight at 8 units a step and a step or two in contact: about 12
    // steps a bounce, 1,667 in 20,000 steps.
    assert!(bounces > 1600, "only {bounces} bounces");
    let ledger = sim.ledger();
    let walls = ledger.counts.wall;
    assert!(walls.abs_diff(bounces) <= 1, "{walls} wall episodes for {bounces} bounces");
    // The episodes alternate between the two walls and each ends before the next starts.
    let episodes: Vec<_> = ledger.episodes.iter().collect();
    for pair in episodes.windows(2) {
        assert_ne!(pair[0].other, pair[1].other, "{pair:?}");
        assert!(pair[0].end_step.is_some_and(|end| end <= pair[1].start_step), "{pair:?}");
    }
    assert!(max_messages <= 4, "Rapier's message storage grew to {max_messages}");
    assert_eq!(max_active, 1, "one pair at most, and it did touch");
    // Between bounces the robot flies free.
    let mut free = false;
    for _ in 0..20 {
        sim.step();
        free |= sim.world().resource::<ActiveContacts>().is_empty();
    }
    assert!(free);
}

fn positions_after(steps: usize) -> Vec<u32> {
    let (mut sim, west, east) = head_on(SwarmControllers::default());
    sim.run(steps);
    [west, east]
        .iter()
        .flat_map(|&s| sim.robots(s))
        .flat_map(|r| {
            let p = sim.position(r);
            [p.x.to_bits(), p.y.to_bits()]
        })
        .collect()
}

#[test]
fn two_runs_of_the_same_setup_give_bit_identical_positions() {
    assert_eq!(positions_after(1500), positions_after(1500));
}

#[test]
fn tracking_actuation_reaches_commanded_velocity_within_a_few_tau_and_respects_max_force() {
    let mut sim = SwarmTestApp::new(DT);
    let robot = Robot { response_time: 0.1, max_force: 300.0, mass: 2.0, ..default() };
    let swarm = sim.spawn_swarm(
        SwarmSpec::new("solo", Vec2::new(5000.0, 0.0))
            .with_robot(robot)
            .with_positions([Vec2::ZERO]),
    );
    let id = sim.robots(swarm)[0];
    let mut max_force = 0.0f32;
    for _ in 0..(5.0 * 0.1 / DT) as usize {
        sim.step();
        max_force = max_force.max(sim.world().get::<RobotForces>(id).unwrap().applied.length());
    }
    let commanded = sim.world().get::<RobotForces>(id).unwrap().commanded;
    assert!(commanded.length() > 30.0);
    let v = sim.velocity(id);
    assert!((v - commanded).length() < 0.02 * commanded.length(), "v {v} vs commanded {commanded}");
    assert!(max_force <= 300.0 + 1e-3, "force reached {max_force}");
}

#[test]
fn arrival_is_announced_once_and_the_swarm_holds_at_its_goal() {
    #[derive(Resource, Default)]
    struct Arrivals(Vec<SwarmArrived>);
    let mut sim = SwarmTestApp::new(DT);
    sim.app.init_resource::<Arrivals>().add_systems(
        PostUpdate,
        (|mut r: MessageReader<SwarmArrived>, mut a: ResMut<Arrivals>| {
            a.0.extend(r.read().copied())
        })
        .after(SwarmSystems::Contacts),
    );
    let goal = Vec2::new(400.0, 300.0);
    let swarm = sim.spawn_swarm(SwarmSpec::new("s", goal).with_positions(grid(
        Vec2::new(100.0, 300.0),
        4,
        40.0,
    )));
    sim.run((40.0 / DT) as usize);
    let arrivals = &sim.world().resource::<Arrivals>().0;
    assert_eq!(arrivals.len(), 1);
    assert_eq!(arrivals[0].swarm, swarm);
    let state = sim.state(swarm);
    assert!(state.centroid.distance(goal) < 30.0, "{state:?}");
    assert_eq!(sim.robots(swarm).len(), 4, "nothing is despawned");
}

#[test]
fn arrival_fires_for_observers_and_re_arms_when_the_goal_moves() {
    #[derive(Resource, Default)]
    struct Observed(Vec<SwarmArrived>);
    let mut sim = SwarmTestApp::new(DT);
    sim.app.init_resource::<Observed>().add_observer(
        |event: On<SwarmArrived>, mut seen: ResMut<Observed>| seen.0.push(*event.event()),
    );
    let first = Vec2::new(400.0, 300.0);
    let swarm = sim.spawn_swarm(SwarmSpec::new("s", first).with_positions(grid(
        Vec2::new(100.0, 300.0),
        4,
        40.0,
    )));
    sim.run((40.0 / DT) as usize);
    let at = sim.state(swarm).arrived_at.expect("arrived at the first goal");
    assert_eq!(sim.world().resource::<Observed>().0.len(), 1);
    // A new goal: arrival is re-armed, and fires again once there.
    let second = Vec2::new(400.0, 700.0);
    sim.world_mut().get_mut::<Swarm>(swarm).unwrap().goal = second;
    sim.step();
    assert_eq!(sim.state(swarm).arrived_at, None);
    sim.run((60.0 / DT) as usize);
    let seen = &sim.world().resource::<Observed>().0;
    assert_eq!(seen.len(), 2, "{seen:?}");
    assert!(seen.iter().all(|e| e.swarm == swarm));
    assert!(seen[1].time > at + 1.0);
    assert_eq!(sim.state(swarm).arrival_goal, Some(second));
    assert!(sim.state(swarm).centroid.distance(second) < 30.0);
}

/// One robot heading for a goal behind a round obstacle on its straight line.
fn robot_behind_obstacle(controller: Steering) -> SwarmTestApp {
    let mut sim = SwarmTestApp::new(DT);
    sim.world_mut().insert_resource(controller);
    sim.spawn_circle_obstacle(Vec2::new(400.0, 300.0), 60.0);
    sim.spawn_swarm(
        SwarmSpec::new("s", Vec2::new(700.0, 300.0)).with_positions([Vec2::new(100.0, 300.0)]),
    );
    sim.run((80.0 / DT) as usize);
    sim
}

#[test]
fn the_fuzzy_controller_steers_round_an_obstacle_the_goal_force_alone_runs_into() {
    let fuzzy = robot_behind_obstacle(Steering::Fuzzy);
    assert_eq!(fuzzy.ledger().counts.total(), 0, "{:?}", fuzzy.ledger().episodes);
    let state =
        fuzzy.app.world().try_query::<&SwarmState>().unwrap().single(fuzzy.world()).copied();
    assert!(state.as_ref().unwrap().arrived_at.is_some(), "{state:?}");
    let blind = robot_behind_obstacle(Steering::GoalOnly);
    assert_eq!(blind.ledger().counts.obstacle, 1, "{:?}", blind.ledger().episodes);
}

#[test]
fn a_route_is_planned_round_a_wall_and_planned_again_when_the_goal_moves() {
    let mut sim = SwarmTestApp::new(DT);
    // A wall from y = 0 to 500 between the start and the goal; open above it.
    sim.spawn_wall(Vec2::new(400.0, 250.0), Vec2::new(40.0, 500.0));
    let goal = Vec2::new(700.0, 250.0);
    let swarm = sim.spawn_swarm(SwarmSpec::new("s", goal).with_positions(grid(
        Vec2::new(100.0, 250.0),
        4,
        40.0,
    )));
    sim.step();
    let route = sim.world().get::<Route>(swarm).unwrap().clone();
    assert_eq!(route.target, Some(goal));
    assert!(!route.blocked && !route.points.is_empty(), "{route:?}");
    // It goes round one end of the wall (y = 0 or 500), clearing it by the swarm's disc
    // (radius ≥ 28 + 8).
    let round_an_end = |r: &Route| r.points.iter().any(|p| p.y > 500.0 + 36.0 || p.y < -36.0);
    assert!(round_an_end(&route), "{route:?}");
    assert_eq!(sim.state(swarm).aim, route.points[0]);
    sim.run((60.0 / DT) as usize);
    assert!(arrived(&sim, swarm), "{:?}", sim.state(swarm));
    assert_eq!(sim.ledger().counts.total(), 0, "{:?}", sim.ledger().episodes);
    // Back to the start side: a new route, and arrival there.
    let back = Vec2::new(100.0, 250.0);
    sim.world_mut().get_mut::<Swarm>(swarm).unwrap().goal = back;
    sim.step();
    let route = sim.world().get::<Route>(swarm).unwrap().clone();
    assert_eq!(route.target, Some(back));
    assert!(round_an_end(&route), "{route:?}");
    sim.run((60.0 / DT) as usize);
    assert!(sim.state(swarm).centroid.distance(back) < 30.0, "{:?}", sim.state(swarm));
    assert_eq!(sim.ledger().counts.total(), 0, "{:?}", sim.ledger().episodes);
    // With routing off the swarm heads straight for its goal.
    sim.world_mut().resource_mut::<RoutingSettings>().enabled = false;
    sim.world_mut().get_mut::<Swarm>(swarm).unwrap().goal = goal;
    sim.step();
    assert_eq!(*sim.world().get::<Route>(swarm).unwrap(), Route::default());
    assert_eq!(sim.state(swarm).aim, goal);
}

#[test]
fn waypoints_are_passed_in_order_and_arrival_comes_only_at_the_goal() {
    #[derive(Resource, Default)]
    struct Seen(Vec<String>);
    let mut sim = SwarmTestApp::new(DT);
    sim.app
        .init_resource::<Seen>()
        .add_observer(|e: On<WaypointReached>, mut seen: ResMut<Seen>| {
            seen.0.push(format!("waypoint {} {}", e.point, e.remaining))
        })
        .add_observer(|_: On<SwarmArrived>, mut seen: ResMut<Seen>| seen.0.push("arrived".into()));
    // Spawned at its goal: without waypoints it would arrive at once.
    let home = Vec2::new(200.0, 200.0);
    let (a, b) = (Vec2::new(600.0, 200.0), Vec2::new(600.0, 600.0));
    let swarm = sim.spawn_swarm(
        SwarmSpec::new("s", home).with_positions(grid(home, 4, 40.0)).with_waypoints([a, b]),
    );
    sim.run((2.0 / DT) as usize);
    assert!(sim.world().resource::<Seen>().0.is_empty());
    assert_eq!(sim.state(swarm).arrived_at, None);
    sim.run((80.0 / DT) as usize);
    assert_eq!(
        sim.world().resource::<Seen>().0,
        ["waypoint [600, 200] 1", "waypoint [600, 600] 0", "arrived"]
    );
    assert!(sim.world().get::<Waypoints>(swarm).unwrap().0.is_empty());
    // A point pushed at run time sends it out again.
    let c = Vec2::new(200.0, 600.0);
    sim.world_mut().get_mut::<Waypoints>(swarm).unwrap().0.push_back(c);
    sim.step();
    assert_eq!(sim.state(swarm).aim, c);
    // The goal force pulls with the whole way left: to c, then home.
    let beyond = sim.state(swarm).beyond;
    assert!((beyond - c.distance(home)).abs() < 1e-3, "{beyond}");
}

#[test]
fn a_consequent_edited_through_reflection_changes_the_force() {
    use bevy::reflect::{GetPath, ReflectRef};
    let mut sim = SwarmTestApp::new(0.02);
    // 800 from its goal: the default goal curve saturates at its last consequent (40).
    let swarm = sim.spawn_swarm(
        SwarmSpec::new("a", Vec2::new(900.0, 100.0)).with_positions([Vec2::new(100.0, 100.0)]),
    );
    let robot = sim.robots(swarm)[0];
    sim.step();
    let goal = |sim: &SwarmTestApp| sim.world().get::<RobotForces>(robot).unwrap().goal.length();
    assert!((goal(&sim) - 40.0).abs() < 1e-3, "{}", goal(&sim));

    // The controllers are reflected field by field and registered, as an inspector needs.
    {
        let registry = sim.world().resource::<AppTypeRegistry>().read();
        for name in ["SwarmControllers", "GoalController", "Peaks", "PairSum", "Passing"] {
            assert!(registry.get_with_short_type_path(name).is_some(), "{name} not registered");
        }
        let s = sim.world().get::<Swarm>(swarm).unwrap();
        let ReflectRef::Struct(controllers) = s.controllers.reflect_ref() else {
            panic!("SwarmControllers is not reflected as a struct")
        };
        assert_eq!(controllers.field_len(), 4);
    }
    // Edit the last consequent through reflection, as an inspector does: the force follows.
    let edit = |sim: &mut SwarmTestApp, path: &str, value: f32| {
        let mut s = sim.world_mut().get_mut::<Swarm>(swarm).unwrap();
        *s.as_reflect_mut().path_mut::<f32>(path).unwrap() = value;
    };
    edit(&mut sim, "controllers.goal.system.output[3]", 25.0);
    sim.step();
    assert!((goal(&sim) - 25.0).abs() < 1e-3, "{}", goal(&sim));
    // An invalid edit (peaks out of order) keeps the last valid curve.
    edit(&mut sim, "controllers.goal.system.input[1]", 900.0);
    sim.step();
    assert!((goal(&sim) - 25.0).abs() < 1e-3, "{}", goal(&sim));
    // So does one that leaves the peaks and consequents of different lengths.
    {
        let mut s = sim.world_mut().get_mut::<Swarm>(swarm).unwrap();
        let input = s.as_reflect_mut().path_mut::<Vec<f32>>("controllers.goal.system.input");
        input.unwrap().push(2000.0);
    }
    sim.step();
    assert!((goal(&sim) - 25.0).abs() < 1e-3, "{}", goal(&sim));
    // Defaults where a user expects them.
    assert_eq!(Swarm::default().controllers, SwarmControllers::default());
    assert_eq!(SwarmColor::default(), SwarmColor::nth(0));
}

/// The obstacle force on a robot at rest (at its goal, so it heads nowhere) is the model's
/// curve at the robot's gap to the obstacle, pointing away from it (each side of it, so both
/// components of the normal count); a gap beyond the safe distance gives none, and so does any
/// gap with a safe distance of zero, overlapping included.
#[test]
fn the_obstacle_force_is_the_models_at_the_gap_pointing_away() {
    let reach = SwarmControllers::default().obstacle.safe_distance;
    let cases = [
        (Vec2::X, 10.0, reach),
        // Within the safe distance of the surface, though not within it plus two radii of the
        // box's near side.
        (Vec2::NEG_X, reach - 5.0, reach),
        (Vec2::Y, 10.0, reach),
        (Vec2::NEG_Y, 2.0, reach),
        (Vec2::X, reach + 5.0, reach),
        (Vec2::X, -2.0, 0.0),
    ];
    for (side, gap, safe_distance) in cases {
        let mut controllers = SwarmControllers::default();
        controllers.obstacle.safe_distance = safe_distance;
        let at = Vec2::new(500.0, 500.0);
        let mut sim = SwarmTestApp::new(DT);
        let swarm = sim.spawn_swarm(
            SwarmSpec::new("one", at).with_controllers(controllers.clone()).with_positions([at]),
        );
        let robot = sim.robots(swarm)[0];
        let radius = sim.world().get::<Robot>(robot).unwrap().radius;
        sim.spawn_circle_obstacle(at + side * (radius + gap + 50.0), 50.0);
        sim.step();
        let force = sim.world().get::<RobotForces>(robot).unwrap().obstacle;
        let away = nalgebra::Vector2::new(-side.x, -side.y);
        let expected =
            model::obstacle_force(&away, gap, &nalgebra::Vector2::zeros(), &controllers.obstacle);
        let expected = Vec2::new(expected.x, expected.y);
        let case = format!("side {side}, gap {gap}, safe distance {safe_distance}");
        assert!(
            force.distance(expected) <= 1e-3 * expected.length().max(1.0),
            "{case}: {force}, expected {expected}"
        );
        if gap < safe_distance {
            assert!(force.dot(-side) > 0.0, "{case}: {force} does not push away");
        } else {
            assert_eq!(force, Vec2::ZERO, "{case}");
        }
    }
}

/// A game may despawn a swarm, robots and all, the moment it arrives (an observer of
/// `SwarmArrived`, applied before the forces): the step goes on, and the other swarm keeps
/// steering to its goal.
#[test]
fn a_swarm_despawned_by_its_arrival_observer_leaves_the_others_steering() {
    let mut sim = SwarmTestApp::new(DT);
    sim.app.add_observer(|event: On<SwarmArrived>, mut commands: Commands| {
        commands.entity(event.event().swarm).despawn();
    });
    let here = Vec2::new(300.0, 300.0);
    let gone = sim.spawn_swarm(SwarmSpec::new("gone", here).with_positions(grid(here, 4, 40.0)));
    let start = Vec2::new(300.0, 800.0);
    let other = sim.spawn_swarm(
        SwarmSpec::new("other", Vec2::new(900.0, 800.0)).with_positions(grid(start, 4, 40.0)),
    );
    sim.run(50);
    assert!(sim.world().get_entity(gone).is_err(), "the arrived swarm was not despawned");
    assert!(sim.state(other).centroid.x > start.x + 10.0, "{:?}", sim.state(other));
}

/// What the contact observers saw: (the entity observed, the event's phase, its episode).
#[derive(Resource, Default)]
struct Observed(Vec<(Entity, ContactPhase, usize)>);

#[test]
fn contacts_are_entity_events_on_both_robots_and_both_swarms() {
    // a moves at 100 units/s towards b and bounces off: one episode, started and ended.
    let (mut sim, ra, rb) =
        two_free_robots(Vec2::ZERO, Vec2::new(50.0, 0.0), Vec2::new(100.0, 0.0), 1.0);
    sim.app.init_resource::<Observed>();
    let swarm_of = |sim: &SwarmTestApp, r: Entity| sim.world().get::<MemberOf>(r).unwrap().0;
    let (sa, sb) = (swarm_of(&sim, ra), swarm_of(&sim, rb));
    // An unrelated robot far away, observed too: it must hear nothing.
    let far = sim.spawn_swarm(
        SwarmSpec::new("far", Vec2::new(0.0, 900.0)).with_positions([Vec2::new(0.0, 900.0)]),
    );
    let far_robot = sim.robots(far)[0];
    for target in [ra, rb, sa, sb, far, far_robot] {
        sim.world_mut().entity_mut(target).observe(
            move |event: On<ContactEvent>, mut seen: ResMut<Observed>| {
                assert_eq!(event.entity, target);
                seen.0.push((target, event.phase, event.episode));
            },
        );
    }
    sim.run(60);
    let ledger = sim.ledger();
    assert_eq!(ledger.episodes.len(), 1, "{:?}", ledger.episodes);
    assert!(ledger.episodes[0].end_time.is_some(), "the bounce ends the episode");
    let mut seen = sim.world().resource::<Observed>().0.clone();
    seen.sort();
    let mut expected: Vec<_> = [ra, rb, sa, sb]
        .into_iter()
        .flat_map(|e| [(e, ContactPhase::Started, 0), (e, ContactPhase::Ended, 0)])
        .collect();
    expected.sort();
    assert_eq!(seen, expected);
}

/// An app with the swarm plugins a game chose, two swarms of nine swapping sides, stepped
/// `steps` times.
fn game_with(plugins: bevy::app::PluginGroupBuilder, steps: usize) -> (App, Entity, Entity) {
    let mut app = App::new();
    app.add_plugins((MinimalPlugins, TransformPlugin))
        .add_plugins(RapierPhysicsPlugin::<NoUserData>::default())
        .add_plugins(plugins)
        .insert_resource(TimestepMode::Fixed { dt: DT, substeps: 1 });
    let west = app.world_mut().spawn_swarm(
        SwarmSpec::new("west", Vec2::new(1000.0, 600.0)).with_positions(grid(
            Vec2::new(200.0, 600.0),
            9,
            40.0,
        )),
    );
    let east = app.world_mut().spawn_swarm(
        SwarmSpec::new("east", Vec2::new(200.0, 600.0)).with_positions(grid(
            Vec2::new(1000.0, 600.0),
            9,
            40.0,
        )),
    );
    app.finish();
    app.cleanup();
    for _ in 0..steps {
        app.update();
    }
    (app, west, east)
}

#[test]
fn a_game_can_leave_out_contact_accounting_and_routing() {
    let steps = (90.0 / DT) as usize;
    let lean = SwarmPlugins::default()
        .build()
        .disable::<SwarmContactsPlugin>()
        .disable::<SwarmRoutingPlugin>();
    let (app, west, east) = game_with(lean, steps);
    let world = app.world();
    assert!(world.get_resource::<ContactLedger>().is_none(), "no contact accounting");
    assert!(world.get_resource::<RoutingSettings>().is_none(), "no routing");
    assert_eq!(world.resource::<SwarmClock>().step, steps as u64);
    // The swarms still steer: the same paths as with every plugin (no obstacle to route round).
    let (full, full_west, full_east) = game_with(SwarmPlugins::default().build(), steps);
    for (swarm, same) in [(west, full_west), (east, full_east)] {
        let state = world.get::<SwarmState>(swarm).unwrap();
        assert!(state.arrived_at.is_some(), "{state:?}");
        assert_eq!(state.centroid, full.world().get::<SwarmState>(same).unwrap().centroid);
    }
    assert_eq!(full.world().resource::<ContactLedger>().counts.total(), 0);
}

/// Every robot's position after `steps` of [`head_on`] with the app's `steering` and each
/// swarm's own (west, east).
fn head_on_steered(
    steering: Steering,
    own: [Option<Steering>; 2],
    steps: usize,
) -> (SwarmTestApp, Entity, Entity) {
    let (mut sim, west, east) = head_on(SwarmControllers::default());
    sim.world_mut().insert_resource(steering);
    for (swarm, own) in [west, east].into_iter().zip(own) {
        if let Some(s) = own {
            sim.world_mut().entity_mut(swarm).insert(SwarmSteering(s));
        }
    }
    sim.run(steps);
    (sim, west, east)
}

fn every_position(sim: &SwarmTestApp, swarms: [Entity; 2]) -> Vec<Vec2> {
    swarms.iter().flat_map(|&s| sim.robots(s)).map(|r| sim.position(r)).collect()
}

#[test]
fn a_swarms_own_steering_is_what_the_apps_would_be() {
    let steps = 400;
    let mut steerings = vec![Steering::GoalOnly, Steering::Fuzzy];
    if cfg!(feature = "orca") {
        steerings.push(Steering::Orca(OrcaSettings::default()));
    }
    for steering in steerings {
        let (app, w, e) = head_on_steered(steering, [None, None], steps);
        let other = match steering {
            Steering::Fuzzy => Steering::GoalOnly,
            _ => Steering::Fuzzy,
        };
        let (own, w2, e2) = head_on_steered(other, [Some(steering); 2], steps);
        assert_eq!(every_position(&app, [w, e]), every_position(&own, [w2, e2]), "{steering:?}");
    }
}

#[test]
fn one_swarm_on_the_goal_force_alone_beside_a_fuzzy_one() {
    let (mut sim, west, east) =
        head_on_steered(Steering::Fuzzy, [Some(Steering::GoalOnly), None], 0);
    let (mut west_avoided, mut east_avoided) = (false, false);
    for _ in 0..(40.0 / DT) as usize {
        sim.step();
        west_avoided |= sim.state(west).avoidance != Vec2::ZERO;
        east_avoided |= sim.state(east).avoidance != Vec2::ZERO;
        for robot in sim.robots(west) {
            let forces = *sim.world().get::<RobotForces>(robot).unwrap();
            assert_eq!((forces.internal, forces.swarm), (Vec2::ZERO, Vec2::ZERO));
        }
    }
    assert!(!west_avoided, "the goal-only swarm computes no avoidance");
    assert!(east_avoided, "the fuzzy swarm avoids the goal-only one");
    // And it still drives on to its goal.
    assert!(arrived(&sim, west) || sim.state(west).centroid.x > 900.0);
}

#[cfg(feature = "orca")]
#[test]
fn one_swarm_on_orca_beside_a_fuzzy_one_passes_without_contact() {
    let orca = Steering::Orca(OrcaSettings::default());
    let (mut sim, west, east) = head_on_steered(Steering::Fuzzy, [Some(orca), None], 0);
    for _ in 0..(90.0 / DT) as usize {
        sim.step();
        assert_eq!(sim.state(west).avoidance, Vec2::ZERO, "ORCA's swarm has no fuzzy avoidance");
    }
    assert!(arrived(&sim, west) && arrived(&sim, east));
    assert_eq!(sim.ledger().counts.inter, 0, "{:?}", sim.ledger().episodes);
}

#[cfg(feature = "orca")]
#[test]
fn one_swarm_on_orca_gives_way_to_one_that_does_not() {
    // East drives straight through on the goal force alone; west's ORCA turns out of its way
    // (ORCA changes west's velocities, and only west's).
    let orca = Steering::Orca(OrcaSettings::default());
    let run = |west_steering| {
        let (mut sim, west, east) =
            head_on_steered(Steering::GoalOnly, [Some(west_steering), None], 0);
        let mut turned = [false, false];
        for _ in 0..(40.0 / DT) as usize {
            sim.step();
            for (k, swarm) in [west, east].into_iter().enumerate() {
                for robot in sim.robots(swarm) {
                    turned[k] |= sim.world().get::<RobotForces>(robot).unwrap().swarm != Vec2::ZERO;
                }
            }
        }
        (sim.ledger().counts.inter, turned)
    };
    let (blind, _) = run(Steering::GoalOnly);
    let (avoided, turned) = run(orca);
    assert!(blind > 0, "two goal-only swarms collide");
    assert_eq!(turned, [true, false]);
    assert!(avoided < blind, "ORCA's swarm: {avoided} inter contacts, blind {blind}");
}

/// How many of the swarm's robots Rapier has put to sleep.
fn asleep(sim: &SwarmTestApp, swarm: Entity) -> usize {
    let sleeping = |r| sim.world().get::<Sleeping>(r).is_some_and(|s| s.sleeping);
    sim.robots(swarm).into_iter().filter(|&r| sleeping(r)).count()
}

#[test]
fn robots_at_rest_sleep_when_allowed_and_wake_when_sent_on() {
    let sent = |sleep| {
        let mut sim = SwarmTestApp::with_plugin(DT, SwarmPlugins::default().with_sleeping(sleep));
        let swarm =
            sim.spawn_swarm(SwarmSpec::new("s", Vec2::new(400.0, 300.0)).with_positions(grid(
                Vec2::new(200.0, 300.0),
                9,
                40.0,
            )));
        let arrival =
            sim.run_until(3_000, |w| w.get::<SwarmState>(swarm).unwrap().arrived_at.is_some());
        assert!(arrival);
        sim.run((20.0 / DT) as usize);
        (sim, swarm)
    };
    let (mut awake, swarm) = sent(false);
    assert_eq!(asleep(&awake, swarm), 0, "robots never sleep by default");
    let (mut sim, swarm) = sent(true);
    assert_eq!(asleep(&sim, swarm), 9, "every robot at rest sleeps");
    // Sent on, they wake and go, as the robots that never slept do.
    for s in [&mut sim, &mut awake] {
        s.world_mut().get_mut::<Swarm>(swarm).unwrap().goal = Vec2::new(600.0, 300.0);
        s.world_mut().get_mut::<SwarmState>(swarm).unwrap().arrived_at = None;
    }
    let went = |s: &mut SwarmTestApp| {
        s.run_until(3_000, |w| w.get::<SwarmState>(swarm).unwrap().arrived_at.is_some())
    };
    assert!(went(&mut awake));
    assert!(went(&mut sim));
    assert_eq!(asleep(&sim, swarm), 0, "awake while they go");
    // Where the robots that never slept arrive (the sleepers started a little behind them).
    let gap = sim.state(swarm).centroid.distance(awake.state(swarm).centroid);
    assert!(gap < 1.0, "{gap} from where the robots that never slept arrived");
}

#[test]
fn a_sleeping_robot_is_woken_by_a_body_that_touches_it() {
    let mut sim = SwarmTestApp::with_plugin(DT, SwarmPlugins::default().with_sleeping(true));
    let parked = sim.spawn_swarm(
        SwarmSpec::new("parked", Vec2::new(200.0, 300.0)).with_positions([Vec2::new(200.0, 300.0)]),
    );
    sim.run((10.0 / DT) as usize);
    assert_eq!(asleep(&sim, parked), 1);
    // A ball the plugin does not steer rolls into it.
    sim.world_mut().spawn((
        RigidBody::Dynamic,
        Collider::ball(8.0),
        GravityScale(0.0),
        Velocity::linear(Vec2::new(200.0, 0.0)),
        Transform::from_xyz(100.0, 300.0, 0.0),
    ));
    let robot = sim.robots(parked)[0];
    sim.run((1.0 / DT) as usize);
    assert_eq!(asleep(&sim, parked), 0);
    let moved = sim.position(robot).distance(Vec2::new(200.0, 300.0));
    assert!(moved > 1.0, "pushed: {}", sim.position(robot));
}
