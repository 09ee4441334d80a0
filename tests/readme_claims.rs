//! README promises that no other test held: CCD for fast robots, the non-finite force
//! counter, the contact messages, `Direct { gain }` actuation, rotated rectangles and
//! polygons as obstacles, and Random spawns' spacing.

use bevy::prelude::*;
use bevy_fuzzy_swarm::fuzzy::Peaks;
use bevy_fuzzy_swarm::harness::SwarmTestApp;
use bevy_fuzzy_swarm::prelude::*;
use bevy_fuzzy_swarm::scene::{SwarmScene, spawn_scene};
use bevy_rapier2d::prelude::*;

const DT: f32 = 0.02;

#[test]
fn robots_fast_enough_to_cross_half_their_radius_in_a_step_get_ccd_and_slow_ones_do_not() {
    let mut sim = SwarmTestApp::new(DT);
    // 0.5 × 8 / 0.02 = 200 units/s is the threshold.
    let fast = sim.spawn_swarm(
        SwarmSpec::new("fast", Vec2::new(500.0, 0.0))
            .with_robot(Robot { max_speed: 201.0, ..Robot::default() })
            .with_positions([Vec2::ZERO]),
    );
    let slow = sim.spawn_swarm(
        SwarmSpec::new("slow", Vec2::new(500.0, 100.0))
            .with_robot(Robot { max_speed: 199.0, ..Robot::default() })
            .with_positions([Vec2::new(0.0, 100.0)]),
    );
    sim.step();
    let ccd = |swarm| sim.world().get::<Ccd>(sim.robots(swarm)[0]).is_some_and(|c| c.enabled);
    assert!(ccd(fast));
    assert!(!ccd(slow));
}

#[test]
fn a_non_finite_force_is_replaced_by_zero_and_counted() {
    let mut sim = SwarmTestApp::new(DT);
    // Tracking a velocity with a huge mass and no force limit: `m · Δv / τ` overflows.
    let robot = Robot { mass: 1.0e38, max_force: f32::INFINITY, ..Robot::default() };
    let swarm = sim.spawn_swarm(
        SwarmSpec::new("wild", Vec2::new(500.0, 0.0))
            .with_robot(robot)
            .with_positions([Vec2::ZERO, Vec2::new(0.0, 40.0)]),
    );
    sim.run(10);
    let zeroed = sim.world().resource::<NonFiniteForces>().zeroed;
    assert!(zeroed >= 10, "only {zeroed} zeroed forces");
    for robot in sim.robots(swarm) {
        assert!(sim.position(robot).is_finite());
        assert_eq!(sim.world().get::<RobotForces>(robot).unwrap().applied, Vec2::ZERO);
    }
    // A sane swarm counts nothing.
    let mut sane = SwarmTestApp::new(DT);
    sane.spawn_swarm(SwarmSpec::new("sane", Vec2::new(500.0, 0.0)).with_positions([Vec2::ZERO]));
    sane.run(10);
    assert_eq!(sane.world().resource::<NonFiniteForces>().zeroed, 0);
}

#[derive(Resource, Default)]
struct Heard(Vec<ContactStarted>, Vec<ContactEnded>);

#[test]
fn contact_messages_match_the_ledger_episode_for_episode() {
    let mut sim = SwarmTestApp::new(DT);
    let mut c = SwarmControllers::default();
    c.avoidance.system = Peaks::new(vec![-100.0, 0.0], vec![0.0, 0.0]).unwrap();
    for (name, from, to) in [("west", 200.0, 1000.0), ("east", 1000.0, 200.0)] {
        sim.spawn_swarm(
            SwarmSpec::new(name, Vec2::new(to, 600.0))
                .with_controllers(c.clone())
                .with_positions((0..4).map(|k| Vec2::new(from, 540.0 + 40.0 * k as f32))),
        );
    }
    sim.app.init_resource::<Heard>().add_systems(
        PostUpdate,
        (|mut s: MessageReader<ContactStarted>,
          mut e: MessageReader<ContactEnded>,
          mut heard: ResMut<Heard>| {
            heard.0.extend(s.read().copied());
            heard.1.extend(e.read().copied());
        })
        .after(SwarmSystems::Contacts),
    );
    sim.run((40.0 / DT) as usize);
    let ledger = sim.ledger();
    let heard = sim.world().resource::<Heard>();
    assert!(!ledger.episodes.is_empty());
    assert_eq!(heard.0.len(), ledger.episodes.len());
    for (k, m) in heard.0.iter().enumerate() {
        let e = &ledger.episodes[m.episode];
        assert_eq!(m.episode, k, "started in the ledger's order");
        assert_eq!((m.kind, m.robot, m.other), (e.kind, e.robot, e.other));
    }
    let ended = ledger.episodes.iter().filter(|e| e.end_step.is_some()).count();
    assert_eq!(heard.1.len(), ended);
    for m in &heard.1 {
        let e = &ledger.episodes[m.episode];
        assert!(e.end_step.is_some());
        assert_eq!((m.kind, m.robot, m.other), (e.kind, e.robot, e.other));
    }
}

#[test]
fn direct_actuation_with_a_gain_settles_at_the_commanded_velocity_against_damping() {
    let gain = 4.0;
    let mut sim = SwarmTestApp::with_plugin(
        DT,
        SwarmPlugins::default().with_actuation(Actuation::Direct { gain }),
    );
    let robot = Robot { mass: 2.0, linear_damping: gain / 2.0, ..Robot::default() };
    let swarm = sim.spawn_swarm(
        SwarmSpec::new("solo", Vec2::new(5000.0, 0.0))
            .with_robot(robot)
            .with_positions([Vec2::ZERO]),
    );
    let id = sim.robots(swarm)[0];
    sim.run((5.0 / DT) as usize);
    let commanded = sim.world().get::<RobotForces>(id).unwrap().commanded;
    let applied = sim.world().get::<RobotForces>(id).unwrap().applied;
    assert!(commanded.length() > 30.0);
    assert!((applied - gain * commanded).length() < 1e-3, "{applied} vs {commanded}");
    let v = sim.velocity(id);
    assert!((v - commanded).length() < 0.03 * commanded.length(), "v {v} vs {commanded}");
}

#[test]
fn rotated_rectangles_and_polygons_are_obstacles_a_robot_touches_at_their_surface() {
    // A square turned 45° (a diamond, its corner towards the robot at 60 units from the
    // centre) and a triangle whose flat face is at x = 560.
    let text = r#"(
        name: "shapes", world: (walls: false), time: (duration: 12.0, record_every: 1),
        controller: GoalOnly,
        obstacles: [
            Rect(center: (600.0, 300.0), size: (84.8528, 84.8528), angle: 45.0),
            Polygon([(560.0, 860.0), (560.0, 940.0), (640.0, 900.0)]),
        ],
        swarms: [
            (name: "a", robots: 1, spawn: Points([(300.0, 300.0)]), goal: (900.0, 300.0)),
            (name: "b", robots: 1, spawn: Points([(300.0, 900.0)]), goal: (900.0, 900.0)),
        ],
    )"#;
    let scene = SwarmScene::parse(text, "shapes.ron").unwrap();
    let mut sim = SwarmTestApp::new(scene.time.dt);
    let swarms = spawn_scene(sim.world_mut(), &scene);
    let (a, b) = (sim.robots(swarms[0])[0], sim.robots(swarms[1])[0]);
    let mut first_touch = [None, None];
    for _ in 0..scene.steps() {
        sim.step();
        for (k, r) in [a, b].into_iter().enumerate() {
            if first_touch[k].is_none()
                && sim
                    .ledger()
                    .episodes
                    .iter()
                    .any(|e| e.robot == r && e.kind == ContactKind::Obstacle)
            {
                first_touch[k] = Some(sim.position(r));
            }
        }
    }
    let ledger = sim.ledger();
    assert_eq!(ledger.counts.obstacle, 2, "{:?}", ledger.episodes);
    assert_eq!(ledger.counts.total(), 2, "{:?}", ledger.episodes);
    // At first touch the robot's centre is one radius (8) from the surface: the diamond's
    // corner at x = 540, the triangle's face at x = 560 (within a step's travel).
    let (pa, pb) = (first_touch[0].unwrap(), first_touch[1].unwrap());
    assert!((pa.x - (540.0 - 8.0)).abs() < 1.3 && (pa.y - 300.0).abs() < 1.0, "{pa}");
    assert!((pb.x - (560.0 - 8.0)).abs() < 1.3 && (pb.y - 900.0).abs() < 1.0, "{pb}");
}

#[test]
fn random_spawns_keep_robots_three_radii_apart_and_inside_their_disc() {
    for seed in 0..5 {
        let text = format!(
            r#"(name: "random", seed: {seed}, robot: (radius: 7.0),
                swarms: [(name: "a", robots: 20, spawn: Random(center: (600.0, 600.0), radius: 160.0), goal: (900.0, 900.0))])"#
        );
        let scene = SwarmScene::parse(&text, "random.ron").unwrap();
        let p = &scene.swarms[0].positions;
        assert_eq!(p.len(), 20);
        for i in 0..p.len() {
            assert!(
                p[i].distance(Vec2::new(600.0, 600.0)) <= 160.0 + 1e-3,
                "seed {seed}: {}",
                p[i]
            );
            for j in i + 1..p.len() {
                assert!(p[i].distance(p[j]) >= 3.0 * 7.0 - 1e-3, "seed {seed}: {} {}", p[i], p[j]);
            }
        }
    }
}

/// One robot of a swarm heading along +x, in an app with `actuation`.
fn one_robot(actuation: Actuation) -> (SwarmTestApp, Entity) {
    let mut sim = SwarmTestApp::with_plugin(DT, SwarmPlugins::default().with_actuation(actuation));
    let swarm = sim
        .spawn_swarm(SwarmSpec::new("solo", Vec2::new(5000.0, 0.0)).with_positions([Vec2::ZERO]));
    let robot = sim.robots(swarm)[0];
    (sim, robot)
}

#[test]
fn a_games_own_force_on_a_robot_adds_up_with_the_steering() {
    // No steering force at all (gain 0): a constant wind of 50 on a robot of mass 1 gives
    // 50 units/s after a second, and the game's `ExternalForce` is left as it set it.
    let (mut sim, robot) = one_robot(Actuation::Direct { gain: 0.0 });
    let wind = ExternalForce { force: Vec2::new(0.0, 50.0), torque: 0.0 };
    sim.world_mut().entity_mut(robot).insert(wind);
    sim.run((1.0 / DT) as usize);
    let v = sim.velocity(robot);
    assert!((v.y - 50.0).abs() < 0.5 && v.x.abs() < 1e-3, "{v}");
    assert_eq!(*sim.world().get::<ExternalForce>(robot).unwrap(), wind);
    // Under Tracking the wind pushes the robot off the line its twin in still air keeps.
    let (mut still, twin) = one_robot(Actuation::Tracking);
    let (mut windy, robot) = one_robot(Actuation::Tracking);
    windy.world_mut().entity_mut(robot).insert(wind);
    still.run(50);
    windy.run(50);
    assert!(still.position(twin).y.abs() < 1e-3);
    let drift = windy.position(robot).y;
    assert!(drift > 0.5, "the wind moved it {drift}");
    assert!((windy.position(robot).x - still.position(twin).x).abs() < 1.0);
}

#[test]
fn velocity_actuation_moves_a_kinematic_robot_at_the_commanded_velocity() {
    let (mut sim, robot) = one_robot(Actuation::Velocity);
    sim.world_mut().entity_mut(robot).insert(RigidBody::KinematicVelocityBased);
    sim.run(10);
    let commanded = sim.world().get::<RobotForces>(robot).unwrap().commanded;
    assert!(commanded.x > 10.0, "{commanded}");
    let before = sim.position(robot);
    sim.step();
    let moved = sim.position(robot) - before;
    let expected = sim.world().get::<RobotForces>(robot).unwrap().commanded * DT;
    assert!((moved - expected).length() < 0.02 * expected.length(), "{moved} vs {expected}");
    assert_eq!(sim.world().get::<RobotForces>(robot).unwrap().applied, Vec2::ZERO);
}

#[test]
fn an_obstacle_collider_on_a_child_entity_is_met_where_the_world_puts_it() {
    // A game builds its level as a hierarchy: the ball collider is a child 100 units to the
    // right of a fixed body at x = 300, so it sits at x = 400.
    let mut sim = SwarmTestApp::new(DT);
    // Driven straight at it (the fuzzy controller would steer round it).
    sim.world_mut().insert_resource(Steering::GoalOnly);
    let parent =
        sim.world_mut().spawn((RigidBody::Fixed, Transform::from_xyz(300.0, 0.0, 0.0))).id();
    let child = sim
        .world_mut()
        .spawn((
            Obstacle,
            Collider::ball(30.0),
            Transform::from_xyz(100.0, 0.0, 0.0),
            ChildOf(parent),
        ))
        .id();
    let swarm = sim.spawn_swarm(
        SwarmSpec::new("to it", Vec2::new(800.0, 0.0)).with_positions([Vec2::new(100.0, 0.0)]),
    );
    let robot = sim.robots(swarm)[0];
    let mut touched_at = None;
    for _ in 0..(20.0 / DT) as usize {
        sim.step();
        if touched_at.is_none() && !sim.ledger().episodes.is_empty() {
            touched_at = Some(sim.position(robot));
        }
    }
    let ledger = sim.ledger();
    assert_eq!(ledger.counts.obstacle, 1, "{:?}", ledger.episodes);
    assert_eq!(ledger.episodes[0].other, child);
    let at = touched_at.unwrap();
    assert!((at.x - (400.0 - 30.0 - 8.0)).abs() < 1.5, "first touch at {at}");
}

#[test]
fn scenes_choose_how_the_internal_force_adds_up() {
    use bevy_fuzzy_swarm::model::PairSum;
    let sum_of = |internal: &str| {
        let text = format!(
            r#"(name: "sum", controllers: (internal: ({internal})),
                swarms: [(name: "a", robots: 4, spawn: Grid(center: (300.0, 300.0), spacing: 40.0), goal: (900.0, 900.0)),
                         (name: "b", robots: 4, spawn: Grid(center: (900.0, 300.0), spacing: 40.0), goal: (300.0, 900.0),
                          controllers: (internal: (sum: Sum)))])"#
        );
        let scene = SwarmScene::parse(&text, "sum.ron").unwrap();
        (scene.swarms[0].controllers.internal.sum, scene.swarms[1].controllers.internal.sum)
    };
    assert_eq!(sum_of(""), (PairSum::MeanAttraction, PairSum::Sum), "the default, a swarm's own");
    assert_eq!(sum_of("sum: Mean").0, PairSum::Mean);
    assert_eq!(sum_of("normalize: true").0, PairSum::Mean, "the older spelling");
    assert_eq!(sum_of("normalize: false").0, PairSum::Sum);
}

/// The per-pair safe distance as scenes write it: scaled by default, `Fixed` or a
/// `safe_distance` alone for the paper's one `d*`, `Scaled(…)` fields over the defaults, a
/// swarm's own over the scene's; bad values and a pair rule for obstacles are refused with the
/// file, line and field.
#[test]
fn scenes_choose_the_safe_distance_of_each_pair() {
    use bevy_fuzzy_swarm::defaults;
    use bevy_fuzzy_swarm::model::PairDistance;
    let text = |avoidance: &str, own: &str| {
        format!(
            "(name: \"pairs\", controllers: (avoidance: ({avoidance})),\n swarms: [\n\
             (name: \"a\", robots: 1, spawn: Points([(300.0, 300.0)]), goal: (900.0, 900.0)),\n\
             (name: \"b\", robots: 1, spawn: Points([(900.0, 300.0)]), goal: (300.0, 900.0),\n\
              controllers: (avoidance: ({own})))])"
        )
    };
    let pairs = |avoidance: &str, own: &str| {
        let scene = SwarmScene::parse(&text(avoidance, own), "pairs.ron").unwrap();
        let c = |i: usize| scene.swarms[i].controllers.avoidance.clone();
        ((c(0).pair, c(0).safe_distance), (c(1).pair, c(1).safe_distance))
    };
    let default = Some(defaults::pair_distance());
    assert_eq!(pairs("", ""), ((default, 100.0), (default, 100.0)));
    assert_eq!(pairs("pair: Fixed", "").0, (None, 100.0));
    assert_eq!(pairs("safe_distance: 70.0", "").0, (None, 70.0), "d* alone is the paper's rule");
    let scaled = PairDistance { closing_time: 2.5, ..defaults::pair_distance() };
    assert_eq!(
        pairs("safe_distance: 70.0, pair: Scaled(closing_time: 2.5)", ""),
        ((Some(scaled), 70.0), (Some(scaled), 70.0)),
        "a swarm inherits the scene's rule"
    );
    let own = PairDistance { swarm: 0.5, ..scaled };
    assert_eq!(pairs("pair: Scaled(closing_time: 2.5)", "pair: Scaled(swarm: 0.5)").1.0, Some(own));
    assert_eq!(pairs("pair: Scaled(closing_time: 2.5)", "pair: Fixed").1, (None, 100.0));

    let error = |avoidance: &str, own: &str| {
        SwarmScene::parse(&text(avoidance, own), "pairs.ron").unwrap_err().to_string()
    };
    let message = error("", "pair: Scaled(robot: -1.0)");
    for words in ["pairs.ron", "line 5", "swarms[1].controllers.avoidance.pair.robot", "-1"] {
        assert!(message.contains(words), "{words}: {message}");
    }
    let message = error("pair: Scaled(closing_time: inf)", "");
    assert!(message.contains("controllers.avoidance.pair.closing_time"), "{message}");
    let obstacle = text("", "").replace(
        "controllers: (avoidance: ()),",
        "controllers: (avoidance: (), obstacle: (pair: Fixed)),",
    );
    let message = SwarmScene::parse(&obstacle, "pairs.ron").unwrap_err().to_string();
    for words in ["pairs.ron", "line 1", "controllers.obstacle.pair", "between swarms"] {
        assert!(message.contains(words), "{words}: {message}");
    }
    let message = error("pair: Scaled(time: 1.0)", "");
    assert!(message.contains("time") && message.contains("closing_time"), "{message}");
}
