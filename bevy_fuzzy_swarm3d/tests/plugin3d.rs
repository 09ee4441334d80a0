//! Headless ECS tests of the 3-D plugin: the fuzzy forces on bevy_rapier3d bodies, and
//! true contacts counted in space (both ways: scenes that must touch do, scenes that must
//! not, don't).

use bevy::prelude::*;
use bevy_fuzzy_swarm3d::fuzzy::Peaks;
use bevy_fuzzy_swarm3d::harness::SwarmTestApp;
use bevy_fuzzy_swarm3d::prelude::*;

const DT: f32 = 0.02;

/// A horizontal layer of `n` drones, `spacing` apart, centred at `center`.
fn layer(center: Vec3, n: usize, spacing: f32) -> Vec<Vec3> {
    let side = (n as f32).sqrt().ceil() as usize;
    let offset = (side as f32 - 1.0) * spacing / 2.0;
    (0..n)
        .map(|k| {
            let at = Vec3::new((k % side) as f32, (k / side) as f32, 0.0) * spacing;
            center + at - Vec3::new(offset, offset, 0.0)
        })
        .collect()
}

/// A cubic lattice of `n` drones, `spacing` apart, centred at `center`.
fn lattice(center: Vec3, n: usize, spacing: f32) -> Vec<Vec3> {
    let side = (n as f32).cbrt().ceil() as usize;
    let offset = (side as f32 - 1.0) * spacing / 2.0;
    (0..n)
        .map(|k| {
            let at =
                Vec3::new((k % side) as f32, (k / side % side) as f32, (k / side / side) as f32);
            center + at * spacing - Vec3::splat(offset)
        })
        .collect()
}

fn no_avoidance() -> SwarmControllers {
    let mut c = SwarmControllers::default();
    c.avoidance.system = Peaks::new(vec![-100.0, 0.0], vec![0.0, 0.0]).unwrap();
    c
}

fn arrived(sim: &SwarmTestApp, swarm: Entity) -> bool {
    sim.state(swarm).arrived_at.is_some()
}

/// The paper's three-swarm scenario lifted into space: three swarms whose paths cross over
/// the middle of a 1200 m cube, at altitudes `z` (red, blue, green).
fn three_swarms(z: [f32; 3], controllers: SwarmControllers) -> (SwarmTestApp, [Entity; 3]) {
    let mut sim = SwarmTestApp::new(DT);
    let mut spawn = |name: &str, from: Vec3, to: Vec3, n: usize| {
        sim.spawn_swarm(
            SwarmSpec::new(name, to)
                .with_controllers(controllers.clone())
                .with_positions(lattice(from, n, 40.0)),
        )
    };
    let red = spawn("red", Vec3::new(150.0, 150.0, z[0]), Vec3::new(1050.0, 1050.0, z[1]), 12);
    let blue = spawn("blue", Vec3::new(1050.0, 150.0, z[1]), Vec3::new(150.0, 1050.0, z[0]), 12);
    let green = spawn("green", Vec3::new(600.0, 1080.0, z[2]), Vec3::new(600.0, 120.0, z[2]), 8);
    (sim, [red, blue, green])
}

#[test]
fn three_swarms_crossing_at_different_altitudes_avoid_each_other_and_arrive() {
    let (mut sim, swarms) = three_swarms([300.0, 400.0, 350.0], SwarmControllers::default());
    sim.run((150.0 / DT) as usize);
    let ledger = sim.ledger();
    assert_eq!(ledger.counts.total(), 0, "episodes: {:?}", ledger.episodes);
    for swarm in swarms {
        assert!(arrived(&sim, swarm), "{:?}", sim.state(swarm));
    }
    let clearance = ledger.min_clearance.expect("measured");
    assert!(clearance.value > 0.0, "{clearance:?}");
}

#[test]
fn the_same_crossing_without_avoidance_collides() {
    let (mut sim, _) = three_swarms([300.0, 300.0, 300.0], no_avoidance());
    sim.run((60.0 / DT) as usize);
    let ledger = sim.ledger();
    assert!(ledger.counts.inter > 0, "{:?}", ledger.counts);
    assert!(ledger.min_clearance.unwrap().value <= 0.0);
}

/// Two swarms of one drone each that cross at right angles over the same point, `dz` apart
/// in altitude, steered by the goal force alone.
fn crossing_pair(dz: f32) -> SwarmTestApp {
    let mut sim = SwarmTestApp::new(DT);
    sim.world_mut().insert_resource(Steering::GoalOnly);
    let (a, b) = (Vec3::new(100.0, 500.0, 300.0), Vec3::new(500.0, 100.0, 300.0 + dz));
    sim.spawn_swarm(SwarmSpec::new("east", a + Vec3::X * 800.0).with_positions([a]));
    sim.spawn_swarm(SwarmSpec::new("north", b + Vec3::Y * 800.0).with_positions([b]));
    sim.run((20.0 / DT) as usize);
    sim
}

#[test]
fn paths_that_cross_in_the_plane_touch_only_at_the_same_altitude() {
    // Robots of radius 8: 40 m of altitude between them is 24 m of air.
    let apart = crossing_pair(40.0);
    assert_eq!(apart.ledger().counts.total(), 0, "{:?}", apart.ledger().episodes);
    let gap = apart.ledger().min_clearance.expect("measured").value;
    assert!((23.0..=24.5).contains(&gap), "closest gap {gap}");
    let level = crossing_pair(0.0);
    assert_eq!(level.ledger().counts.inter, 1, "{:?}", level.ledger().episodes);
}

/// Two swarms stacked straight above one another that swap altitudes.
fn stacked(controllers: SwarmControllers) -> (SwarmTestApp, Entity, Entity) {
    let mut sim = SwarmTestApp::new(DT);
    let (low, high) = (Vec3::new(600.0, 600.0, 200.0), Vec3::new(600.0, 600.0, 800.0));
    let climbing = sim.spawn_swarm(
        SwarmSpec::new("climbing", high)
            .with_controllers(controllers.clone())
            .with_positions(layer(low, 9, 40.0)),
    );
    let descending = sim.spawn_swarm(
        SwarmSpec::new("descending", low)
            .with_controllers(controllers)
            .with_positions(layer(high, 9, 40.0)),
    );
    (sim, climbing, descending)
}

#[test]
fn swarms_straight_above_one_another_step_aside_and_swap_altitudes() {
    let (mut sim, climbing, descending) = stacked(SwarmControllers::default());
    sim.run((90.0 / DT) as usize);
    let ledger = sim.ledger();
    assert_eq!(ledger.counts.total(), 0, "episodes: {:?}", ledger.episodes);
    assert!(arrived(&sim, climbing) && arrived(&sim, descending));
    // Each ended at the other's altitude.
    let (a, b) = (sim.state(climbing), sim.state(descending));
    assert!(a.centroid.z > 700.0 && b.centroid.z < 300.0, "{a:?} {b:?}");
}

#[test]
fn stacked_swarms_without_avoidance_collide() {
    let (mut sim, ..) = stacked(no_avoidance());
    sim.run((30.0 / DT) as usize);
    assert!(sim.ledger().counts.inter > 0, "{:?}", sim.ledger().counts);
}

#[test]
fn a_drone_driven_into_the_ground_and_a_sphere_gives_one_episode_each() {
    let mut sim = SwarmTestApp::new(DT);
    sim.world_mut().insert_resource(Steering::GoalOnly);
    let ground = sim.spawn_wall(Vec3::new(600.0, 600.0, -10.0), Vec3::new(1200.0, 1200.0, 20.0));
    let sphere = sim.spawn_circle_obstacle(Vec3::new(300.0, 500.0, 100.0), 30.0);
    let landing = sim.spawn_swarm(
        SwarmSpec::new("landing", Vec3::new(100.0, 100.0, -200.0))
            .with_positions([Vec3::new(100.0, 100.0, 100.0)]),
    );
    let to_sphere = sim.spawn_swarm(
        SwarmSpec::new("to sphere", Vec3::new(600.0, 500.0, 100.0))
            .with_positions([Vec3::new(100.0, 500.0, 100.0)]),
    );
    sim.run((20.0 / DT) as usize);
    let ledger = sim.ledger();
    assert_eq!(ledger.counts.wall, 1, "{:?}", ledger.episodes);
    assert_eq!(ledger.counts.obstacle, 1, "{:?}", ledger.episodes);
    assert_eq!(ledger.counts.total(), 2);
    let by_kind = |kind| ledger.episodes.iter().find(|e| e.kind == kind).unwrap();
    assert_eq!(
        (by_kind(ContactKind::Wall).other, by_kind(ContactKind::Wall).swarm),
        (ground, landing)
    );
    assert_eq!(
        (by_kind(ContactKind::Obstacle).other, by_kind(ContactKind::Obstacle).swarm),
        (sphere, to_sphere)
    );
    // Resting on the ground: the drone's centre one radius above it.
    let robot = sim.robots(landing)[0];
    let z = sim.position(robot).z;
    assert!((7.0..=8.5).contains(&z), "resting at z = {z}");
}

/// One drone heading for a goal behind a sphere on its straight line.
fn drone_behind_sphere(steering: Steering) -> SwarmTestApp {
    let mut sim = SwarmTestApp::new(DT);
    sim.world_mut().insert_resource(steering);
    sim.spawn_circle_obstacle(Vec3::new(400.0, 300.0, 300.0), 60.0);
    let from = Vec3::new(100.0, 300.0, 300.0);
    sim.spawn_swarm(SwarmSpec::new("s", Vec3::new(700.0, 300.0, 300.0)).with_positions([from]));
    sim.run((80.0 / DT) as usize);
    sim
}

#[test]
fn the_fuzzy_controller_flies_round_a_sphere_the_goal_force_alone_hits() {
    let fuzzy = drone_behind_sphere(Steering::Fuzzy);
    assert_eq!(fuzzy.ledger().counts.total(), 0, "{:?}", fuzzy.ledger().episodes);
    let state = fuzzy.world().try_query::<&SwarmState>().unwrap().single(fuzzy.world()).copied();
    assert!(state.as_ref().unwrap().arrived_at.is_some(), "{state:?}");
    let blind = drone_behind_sphere(Steering::GoalOnly);
    assert_eq!(blind.ledger().counts.obstacle, 1, "{:?}", blind.ledger().episodes);
}

#[test]
fn a_compressed_lattice_spreads_in_space_without_touching() {
    let mut sim = SwarmTestApp::new(DT);
    let desired = SwarmControllers::default().internal.desired_distance;
    let at = Vec3::new(500.0, 500.0, 500.0);
    let swarm = sim.spawn_swarm(SwarmSpec::new("s", at).with_positions(lattice(at, 27, 20.0)));
    sim.run((30.0 / DT) as usize);
    assert_eq!(sim.ledger().counts.total(), 0, "{:?}", sim.ledger().episodes);
    let robots: Vec<Vec3> = sim.robots(swarm).iter().map(|&r| sim.position(r)).collect();
    // It spread in all three axes, not only in a plane.
    let spread = |axis: usize| {
        let (lo, hi) = robots
            .iter()
            .fold((f32::MAX, f32::MIN), |(lo, hi), p| (lo.min(p[axis]), hi.max(p[axis])));
        hi - lo
    };
    for axis in 0..3 {
        assert!(spread(axis) > 1.5 * desired, "axis {axis}: {}", spread(axis));
    }
    let nearest = robots
        .iter()
        .map(|p| robots.iter().filter(|q| *q != p).map(|q| p.distance(*q)).fold(f32::MAX, f32::min))
        .sum::<f32>()
        / robots.len() as f32;
    assert!((0.85 * desired..=1.1 * desired).contains(&nearest), "{nearest} vs {desired}");
}

fn positions_after(steps: usize) -> Vec<[u32; 3]> {
    let (mut sim, swarms) = three_swarms([300.0, 400.0, 350.0], SwarmControllers::default());
    sim.run(steps);
    swarms
        .iter()
        .flat_map(|&s| sim.robots(s))
        .map(|r| sim.position(r).to_array().map(f32::to_bits))
        .collect()
}

#[test]
fn two_runs_of_the_same_setup_give_bit_identical_positions() {
    assert_eq!(positions_after(600), positions_after(600));
}

/// A wall across the world at x = 500, from the ground to the ceiling, with a 140 m square
/// window round (500, 600, 300) (and reaching far beyond the world either side); a swarm of four flies low from one side to the
/// other, its straight line through the wall below and beside the window.
fn wall_with_window(routing: bool) -> (SwarmTestApp, Entity) {
    let mut sim = SwarmTestApp::new(DT);
    let mut settings = sim.world().get_resource::<RoutingSettings>().copied().unwrap_or_default();
    settings.enabled = routing;
    sim.world_mut().insert_resource(settings);
    for (center, size) in [
        // The ground and the ceiling.
        (Vec3::new(500.0, 600.0, -10.0), Vec3::new(1600.0, 4400.0, 20.0)),
        (Vec3::new(500.0, 600.0, 610.0), Vec3::new(1600.0, 4400.0, 20.0)),
        // The wall, far wider than the world either side of the window.
        (Vec3::new(500.0, -235.0, 300.0), Vec3::new(20.0, 1530.0, 600.0)),
        (Vec3::new(500.0, 1435.0, 300.0), Vec3::new(20.0, 1530.0, 600.0)),
        (Vec3::new(500.0, 600.0, 115.0), Vec3::new(20.0, 140.0, 230.0)),
        (Vec3::new(500.0, 600.0, 485.0), Vec3::new(20.0, 140.0, 230.0)),
    ] {
        sim.spawn_wall(center, size);
    }
    let swarm = sim.spawn_swarm(
        SwarmSpec::new("through", Vec3::new(850.0, 300.0, 100.0)).with_positions(layer(
            Vec3::new(150.0, 250.0, 120.0),
            4,
            40.0,
        )),
    );
    (sim, swarm)
}

/// Runs `sim` for `seconds`; where the swarm's centroid crossed the plane x = 500.
fn crossing_of_the_wall(sim: &mut SwarmTestApp, swarm: Entity, seconds: f32) -> Option<Vec3> {
    let mut crossed = None;
    for _ in 0..(seconds / DT) as usize {
        let before = sim.state(swarm).centroid;
        sim.step();
        let after = sim.state(swarm).centroid;
        if before.x < 500.0 && after.x >= 500.0 && crossed.is_none() {
            crossed = Some(after);
        }
    }
    crossed
}

#[test]
fn a_route_through_a_window_takes_a_swarm_past_a_wall_it_would_stall_at() {
    let (mut sim, swarm) = wall_with_window(true);
    let crossed = crossing_of_the_wall(&mut sim, swarm, 150.0).expect("it crossed the wall");
    assert_eq!(sim.ledger().counts.total(), 0, "{:?}", sim.ledger().episodes);
    assert!(arrived(&sim, swarm), "{:?}", sim.state(swarm));
    // Through the window (530..670 across, 230..370 up), not round the wall's ends.
    assert!(
        (530.0..670.0).contains(&crossed.y) && (230.0..370.0).contains(&crossed.z),
        "{crossed}"
    );
    // Without routes the obstacle force holds it against the wall.
    let (mut blind, swarm) = wall_with_window(false);
    assert_eq!(crossing_of_the_wall(&mut blind, swarm, 150.0), None);
    assert!(!arrived(&blind, swarm), "{:?}", blind.state(swarm));
    assert!(blind.state(swarm).centroid.x < 500.0);
}
