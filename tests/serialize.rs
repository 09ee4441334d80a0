//! Feature `serialize`: the plugin's components and resources go through serde and come back
//! the same (a save game, a network message), and a fuzzy system read back is validated.

use bevy::prelude::*;
use bevy_fuzzy_swarm::harness::SwarmTestApp;
use bevy_fuzzy_swarm::model::Formation;
use bevy_fuzzy_swarm::prelude::*;
use serde::Serialize;
use serde::de::DeserializeOwned;

/// Writes `value` as RON, reads it back and writes it again: the same text both times, and
/// the value read back equal where the type can say so.
fn round_trip<T: Serialize + DeserializeOwned>(value: &T) -> T {
    let text = ron::to_string(value).unwrap();
    let back: T = ron::from_str(&text).unwrap_or_else(|e| panic!("{text}\n{e}"));
    assert_eq!(ron::to_string(&back).unwrap(), text);
    back
}

#[test]
fn components_and_resources_round_trip() {
    let mut app = SwarmTestApp::new(0.05);
    let swarm = app.spawn_swarm(
        SwarmSpec::new("west", Vec2::new(300.0, 0.0))
            .with_positions([Vec2::ZERO, Vec2::new(30.0, 0.0), Vec2::new(15.0, 20.0)])
            .with_formation(Formation::Ring)
            .with_waypoints([Vec2::new(150.0, 80.0)]),
    );
    app.spawn_swarm(
        SwarmSpec::new("east", Vec2::new(0.0, 0.0))
            .with_positions([Vec2::new(300.0, 5.0), Vec2::new(330.0, 5.0)]),
    );
    app.spawn_circle_obstacle(Vec2::new(150.0, -60.0), 20.0);
    app.run(200);
    let world = app.world_mut();

    let value = world.get::<Swarm>(swarm).unwrap().clone();
    let back = round_trip(&value);
    assert_eq!(back.controllers, value.controllers, "the fuzzy systems come back");
    assert_eq!(back.goal, value.goal);
    assert_eq!(round_trip(world.get::<SwarmState>(swarm).unwrap()), *world.get(swarm).unwrap());
    assert_eq!(round_trip(&SwarmColor::nth(3)), SwarmColor::nth(3));
    assert_eq!(round_trip(world.get::<Waypoints>(swarm).unwrap()), *world.get(swarm).unwrap());
    assert_eq!(round_trip(world.get::<Route>(swarm).unwrap()), *world.get(swarm).unwrap());
    let template = world.get::<bevy_fuzzy_swarm::plugin::FormationTemplate>(swarm).unwrap();
    assert_eq!(round_trip(template), *template);

    let robot = world.get::<SwarmMembers>(swarm).unwrap().robots()[0];
    assert_eq!(round_trip(world.get::<Robot>(robot).unwrap()), *world.get(robot).unwrap());
    assert_eq!(round_trip(world.get::<MemberOf>(robot).unwrap()), MemberOf(swarm));
    assert_eq!(round_trip(world.get::<RobotForces>(robot).unwrap()), *world.get(robot).unwrap());

    assert_eq!(round_trip(world.resource::<SwarmClock>()), *world.resource::<SwarmClock>());
    let ledger = world.resource::<ContactLedger>();
    let back = round_trip(ledger);
    assert_eq!(back.counts, ledger.counts);
    assert_eq!(back.episodes, ledger.episodes);
    assert_eq!(back.min_clearance, ledger.min_clearance);
    assert!(ledger.min_clearance.is_some(), "the two swarms were measured");
    round_trip(world.resource::<ContactSettings>());
    round_trip(world.resource::<Actuation>());
}

#[test]
fn a_fuzzy_system_read_back_is_validated() {
    let peaks: Peaks = ron::from_str("Peaks(input: [0.0, 10.0], output: [0.0, 5.0])").unwrap();
    assert_eq!(peaks.eval(5.0), 2.5);
    let err = ron::from_str::<Peaks>("Peaks(input: [10.0, 0.0], output: [0.0, 5.0])")
        .expect_err("decreasing peaks read back");
    assert!(err.to_string().contains("increasing"), "{err}");
    // What is written is what evaluates: the scene file's form.
    assert_eq!(ron::to_string(&peaks).unwrap(), "Peaks(input:[0.0,10.0],output:[0.0,5.0])");
}
