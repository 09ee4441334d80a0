//! The contact ledger against independent recounts from positions recorded after every
//! physics step: fast passes from head-on to graze, with and without substeps; random
//! encounters of robots, obstacles and walls; the clearance against a brute-force minimum.

use std::collections::BTreeSet;

use bevy::prelude::*;
use bevy_fuzzy_swarm::fuzzy::Peaks;
use bevy_fuzzy_swarm::harness::SwarmTestApp;
use bevy_fuzzy_swarm::prelude::*;
use bevy_rapier2d::prelude::*;
use proptest::prelude::*;

const DT: f32 = 0.02;
const RELATIVE_TOLERANCE: f64 = 1e-3;

/// A goal controller whose output is `speed` at every distance.
fn constant_goal(speed: f32) -> SwarmControllers {
    let mut c = SwarmControllers::default();
    c.goal.system = Peaks::new(vec![0.0, 1.0e6], vec![speed, speed]).unwrap();
    c
}

fn robot(radius: f32, speed: f32) -> Robot {
    Robot { radius, max_speed: speed, max_force: 1.0e7, ..Robot::default() }
}

/// A one-robot swarm at `at`, driven towards `goal` at `speed` (and already moving at it).
fn one_robot_swarm(
    sim: &mut SwarmTestApp,
    name: &str,
    at: Vec2,
    goal: Vec2,
    radius: f32,
    speed: f32,
) -> Entity {
    let swarm = sim.spawn_swarm(
        SwarmSpec::new(name, goal)
            .with_robot(robot(radius, speed))
            .with_controllers(constant_goal(speed))
            .with_positions([at]),
    );
    let r = sim.robots(swarm)[0];
    sim.world_mut().get_mut::<Velocity>(r).unwrap().linear = (goal - at).normalize() * speed;
    r
}

/// What a static collider is, for the independent distance.
#[derive(Clone, Copy, Debug)]
enum StaticShape {
    Circle { center: Vec2, radius: f32 },
    Box { center: Vec2, half: Vec2 },
}

impl StaticShape {
    /// Distance from `p` to the shape (negative inside), in f64.
    fn distance(&self, p: Vec2) -> f64 {
        match *self {
            StaticShape::Circle { center, radius } => {
                let d = (p - center).as_dvec2();
                d.length() - f64::from(radius)
            }
            StaticShape::Box { center, half } => {
                let d = (p - center).as_dvec2().abs() - half.as_dvec2();
                let outside = d.max(bevy::math::DVec2::ZERO).length();
                outside + d.x.max(d.y).min(0.0)
            }
        }
    }
}

/// Robots and static colliders the recount knows of.
#[derive(Default)]
struct World2 {
    robots: Vec<(Entity, f32)>,
    statics: Vec<(Entity, StaticShape)>,
}

/// A set of collider pairs, each as (smaller entity, larger entity).
type Pairs = BTreeSet<(Entity, Entity)>;
/// The brute-force gaps of the pairs near or within the tolerance.
type Gaps = std::collections::BTreeMap<(Entity, Entity), f64>;

/// Gaps this close to the tolerance may fall either way between the ledger's `f32` and
/// this recount's `f64`.
const BAND: f64 = 1e-4;

/// The pairs within the tolerance now, from the robots' `Transform`s, brute force: those
/// surely within it, and those within [`BAND`] of it.
fn touching_now(sim: &SwarmTestApp, w: &World2) -> (Pairs, Pairs, Gaps) {
    let (mut sure, mut unsure, mut gaps) = (BTreeSet::new(), BTreeSet::new(), Gaps::new());
    let mut judge = |a: Entity, b: Entity, gap: f64, tolerance: f64| {
        let pair = (a.min(b), a.max(b));
        if gap <= tolerance + BAND {
            gaps.insert(pair, gap);
        }
        if (gap - tolerance).abs() <= BAND {
            unsure.insert(pair);
        } else if gap <= tolerance {
            sure.insert(pair);
        }
    };
    let pos: Vec<Vec2> = w.robots.iter().map(|&(e, _)| sim.position(e)).collect();
    for i in 0..w.robots.len() {
        let (a, ra) = w.robots[i];
        for j in i + 1..w.robots.len() {
            let (b, rb) = w.robots[j];
            let gap = pos[i].as_dvec2().distance(pos[j].as_dvec2()) - f64::from(ra + rb);
            judge(a, b, gap, RELATIVE_TOLERANCE * f64::from(ra.min(rb)));
        }
        for &(s, shape) in &w.statics {
            let gap = shape.distance(pos[i]) - f64::from(ra);
            judge(a, s, gap, RELATIVE_TOLERANCE * f64::from(ra));
        }
    }
    (sure, unsure, gaps)
}

/// The ledger's pairs in contact now, checked against the brute-force recount, and each
/// open episode's largest penetration against the largest overlap the recount saw in it
/// (`deepest`, kept across steps by the caller).
fn checked_active(
    sim: &SwarmTestApp,
    w: &World2,
    deepest: &mut Gaps,
    when: &str,
) -> BTreeSet<(Entity, Entity)> {
    let (sure, unsure, gaps) = touching_now(sim, w);
    let active: BTreeSet<_> = sim.world().resource::<ActiveContacts>().pairs().collect();
    let missed: Vec<_> = sure.difference(&active).collect();
    let extra: Vec<_> = active.difference(&sure).filter(|p| !unsure.contains(p)).collect();
    assert!(missed.is_empty() && extra.is_empty(), "{when}: missed {missed:?}, extra {extra:?}");
    deepest.retain(|pair, _| active.contains(pair));
    let contacts = sim.world().resource::<ActiveContacts>();
    for &pair in &active {
        let overlap = (-gaps[&pair]).max(0.0);
        let deepest = deepest.entry(pair).or_insert(0.0);
        *deepest = deepest.max(overlap);
        let episode = &sim.ledger().episodes[contacts.episode(pair.0, pair.1).unwrap()];
        assert!(
            (f64::from(episode.max_penetration) - *deepest).abs() < 1e-3,
            "{when}: {episode:?} against a deepest overlap of {deepest}"
        );
    }
    active
}

/// Episodes `(pair, first physics step touching, first physics step apart)` from a record
/// of the touching pairs after each physics step (1-based).
type Recount = Vec<((Entity, Entity), usize, Option<usize>)>;

fn episodes_of(record: &[BTreeSet<(Entity, Entity)>]) -> Recount {
    let mut out: Recount = Vec::new();
    let mut open: std::collections::BTreeMap<(Entity, Entity), usize> = Default::default();
    for (k, now) in record.iter().enumerate() {
        let k = k + 1;
        for &pair in now {
            if let std::collections::btree_map::Entry::Vacant(slot) = open.entry(pair) {
                slot.insert(out.len());
                out.push((pair, k, None));
            }
        }
        open.retain(|pair, &mut index| {
            let still = now.contains(pair);
            if !still {
                out[index].2 = Some(k);
            }
            still
        });
    }
    out.sort_by_key(|&(pair, start, _)| (start, pair));
    out
}

/// The ledger's episodes in the same terms (the physics step from the episode's time).
fn ledger_episodes(sim: &SwarmTestApp, physics_dt: f32) -> Recount {
    let index = |t: f32| (f64::from(t) / f64::from(physics_dt)).round() as usize;
    let mut out: Recount = sim
        .ledger()
        .episodes
        .iter()
        .map(|e| {
            let pair = (e.robot.min(e.other), e.robot.max(e.other));
            (pair, index(e.start_time), e.end_time.map(index))
        })
        .collect();
    out.sort_by_key(|&(pair, start, _)| (start, pair));
    out
}

/// What the brute-force recount saw after each physics step: the pairs surely within the
/// tolerance, and every pair that was ever within [`BAND`] of it (where `f32` and `f64` may
/// disagree, so the recount decides nothing about that pair).
struct Recorded {
    sure: Vec<Pairs>,
    /// The pairs within the band, step by step.
    unsure: Vec<Pairs>,
    band: Pairs,
}

impl Recorded {
    /// For each pair the recount saw touch: the first physics step (1-based) it surely did,
    /// where the band had not been reached before it (the start is then the recount's own).
    fn first_touches(&self) -> Vec<((Entity, Entity), usize)> {
        let mut out: Vec<((Entity, Entity), usize)> = Vec::new();
        let mut doubtful = Pairs::new();
        for (k, (sure, unsure)) in self.sure.iter().zip(&self.unsure).enumerate() {
            for &pair in sure {
                if !doubtful.contains(&pair) && !out.iter().any(|(p, _)| *p == pair) {
                    out.push((pair, k + 1));
                }
            }
            doubtful.extend(unsure.iter().copied());
        }
        out
    }

    /// Whether any pair surely touched at some step.
    fn touched(&self) -> bool {
        self.sure.iter().any(|s| !s.is_empty())
    }

    /// The episodes the recount alone gives, leaving out the pairs it could not decide.
    fn episodes(&self) -> Recount {
        let mut out = episodes_of(&self.sure);
        out.retain(|(pair, ..)| !self.band.contains(pair));
        out
    }

    /// The ledger's episodes, leaving out the same pairs.
    fn ledger_episodes(&self, sim: &SwarmTestApp, physics_dt: f32) -> Recount {
        let mut out = ledger_episodes(sim, physics_dt);
        out.retain(|(pair, ..)| !self.band.contains(pair));
        out
    }
}

/// Runs `steps` steps of `substeps` physics steps each, checking after every physics step
/// the ledger's active pairs against the brute-force recount and the clearance against the
/// ledger; returns what the recount saw.
fn run_recorded(sim: &mut SwarmTestApp, w: &World2, steps: usize, substeps: usize) -> Recorded {
    let mut recorded = Recorded { sure: Vec::new(), unsure: Vec::new(), band: Pairs::new() };
    let mut deepest = Gaps::new();
    for _ in 0..steps * substeps {
        sim.physics_step();
        let when = format!("after physics step {}", recorded.sure.len() + 1);
        checked_active(sim, w, &mut deepest, &when);
        assert_consistent(sim);
        let (sure, unsure, _) = touching_now(sim, w);
        recorded.sure.push(sure);
        recorded.band.extend(unsure.iter().copied());
        recorded.unsure.push(unsure);
    }
    recorded
}

/// An exact clearance at or below the tolerance always has its contact in the ledger, and
/// every episode names its colliders as documented: the robot first (for robot pairs, the
/// smaller entity), the other's swarm exactly when it is a robot.
fn assert_consistent(sim: &SwarmTestApp) {
    let ledger = sim.ledger();
    let is_robot = |e: Entity| sim.world().get::<Robot>(e).is_some();
    for e in &ledger.episodes {
        assert!(is_robot(e.robot), "{e:?}");
        assert_eq!(e.other_swarm.is_some(), is_robot(e.other), "{e:?}");
        if e.other_swarm.is_some() {
            assert!(e.robot < e.other, "{e:?}");
        }
    }
    let active = sim.world().resource::<ActiveContacts>();
    let radius = |e: Entity| sim.world().get::<Robot>(e).unwrap().radius;
    let touching = |c: &Clearance| {
        let (a, b) = c.robots.unwrap();
        c.value <= 1e-3 * radius(a).min(radius(b))
    };
    if let Some(c) = ledger.last_clearance.filter(|c| c.exact && touching(c)) {
        let (a, b) = c.robots.unwrap();
        let episode = active.episode(a, b).expect("a touching clearance without a contact");
        assert_eq!(ledger.episodes[episode].kind, ContactKind::Inter);
    }
    for c in ledger.min_clearance.iter().chain(ledger.swarm_min_clearance.values()) {
        if c.exact && touching(c) {
            let (a, b) = c.robots.unwrap();
            let held = ledger.episodes.iter().any(|e| {
                (e.robot.min(e.other), e.robot.max(e.other)) == (a.min(b), a.max(b))
                    && e.kind == ContactKind::Inter
                    && e.start_time <= c.time
                    && e.end_time.is_none_or(|t| t > c.time)
            });
            assert!(held, "clearance {c:?} has no episode: {:?}", ledger.episodes);
        }
    }
}

/// Two one-robot swarms (radius 8) on parallel lines `offset` apart, closing at `2 · speed`.
fn parallel_pass(speed: f32, offset: f32, substeps: usize) -> (SwarmTestApp, World2) {
    let mut sim = SwarmTestApp::with_substeps(DT, substeps, SwarmPlugins::default());
    sim.world_mut().insert_resource(Steering::GoalOnly);
    // They meet after about ten steps.
    let start = speed * DT * 10.0 + 20.0;
    let a =
        one_robot_swarm(&mut sim, "a", Vec2::new(-start, 0.0), Vec2::new(1.0e5, 0.0), 8.0, speed);
    let b = one_robot_swarm(
        &mut sim,
        "b",
        Vec2::new(start, offset),
        Vec2::new(-1.0e5, offset),
        8.0,
        speed,
    );
    (sim, World2 { robots: vec![(a, 8.0), (b, 8.0)], statics: Vec::new() })
}

#[test]
fn fast_passes_from_head_on_to_graze_match_a_recount_from_every_physics_step() {
    let mut touched = 0;
    for substeps in [1, 4] {
        for speed in [100.0, 300.0, 600.0, 1200.0] {
            for offset in [0.0, 8.0, 12.0, 15.0, 15.9, 16.5] {
                let (mut sim, w) = parallel_pass(speed, offset, substeps);
                let record = run_recorded(&mut sim, &w, 30, substeps);
                let context = format!("speed {speed}, offset {offset}, substeps {substeps}");
                // These passes never graze the tolerance's edge: the recount decides them all.
                assert!(record.band.is_empty(), "{context}: a gap within the band");
                let physics_dt = DT / substeps as f32;
                assert_eq!(ledger_episodes(&sim, physics_dt), record.episodes(), "{context}");
                let ever_overlapped = record.touched();
                assert_eq!(
                    sim.ledger().counts.inter > 0,
                    ever_overlapped,
                    "speed {speed}, offset {offset}, substeps {substeps}"
                );
                if offset > 16.0 {
                    assert_eq!(sim.ledger().counts.total(), 0, "speed {speed}: a near miss");
                }
                touched += usize::from(ever_overlapped);
            }
        }
    }
    // Head-on and half-radius overlaps always touch (at every speed, CCD stops tunnelling).
    assert!(touched >= 2 * 4 * 2, "only {touched} runs touched");
}

#[test]
fn the_measured_misses_are_now_contacts() {
    // v 600 with offset 8 and v 300 with offset 12 overlapped for a recorded step while
    // the old ledger listed no contact.
    for (speed, offset) in [(600.0, 8.0), (300.0, 12.0), (100.0, 15.0)] {
        let (mut sim, _) = parallel_pass(speed, offset, 1);
        sim.run(40);
        let ledger = sim.ledger();
        assert!(ledger.counts.inter >= 1, "speed {speed}, offset {offset}: {:?}", ledger.episodes);
        let c = ledger.min_clearance.unwrap();
        assert!(c.exact && c.value <= 0.0, "{c:?}");
    }
}

#[test]
fn an_overlap_inside_one_step_is_seen_with_substeps() {
    // At 1,200 units/s (24 units a step) with an offset of 15.5 the discs overlap while
    // their centres are within 3.9 units along x: a whole step may jump over it, steps of
    // an eighth see it.
    let (mut plain, w1) = parallel_pass(1200.0, 15.5, 1);
    let r1 = run_recorded(&mut plain, &w1, 30, 1);
    let (mut fine, w8) = parallel_pass(1200.0, 15.5, 8);
    let r8 = run_recorded(&mut fine, &w8, 30, 8);
    assert!(r1.band.is_empty() && r8.band.is_empty(), "a gap within the band");
    assert_eq!(ledger_episodes(&fine, DT / 8.0), r8.episodes());
    assert_eq!(ledger_episodes(&plain, DT), r1.episodes());
    assert!(fine.ledger().counts.inter >= 1, "{:?}", fine.ledger().episodes);
    // The step numbers are the steps (of dt) the substeps ran in.
    for e in &fine.ledger().episodes {
        let step = (f64::from(e.start_time) / f64::from(DT)).ceil() as u64;
        assert_eq!(e.start_step, step, "{e:?}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    /// Random fast encounters of two robots (any radii, speeds and offsets) and a robot
    /// with an obstacle and a wall: after every physics step the ledger's active pairs are
    /// exactly the pairs within the tolerance, and the clearance never contradicts it.
    #[test]
    fn random_fast_encounters_match_the_brute_force_recount(
        speed in 50.0f32..1500.0,
        offset in -30.0f32..30.0,
        ra in 3.0f32..15.0,
        rb in 3.0f32..15.0,
        substeps in 1usize..4,
        obstacle_radius in 10.0f32..60.0,
    ) {
        let mut sim = SwarmTestApp::with_substeps(DT, substeps, SwarmPlugins::default());
        sim.world_mut().insert_resource(Steering::GoalOnly);
        let start = speed * DT * 8.0 + 40.0;
        let a = one_robot_swarm(&mut sim, "a", Vec2::new(-start, 0.0), Vec2::new(1.0e5, 0.0), ra, speed);
        let b = one_robot_swarm(&mut sim, "b", Vec2::new(start, offset), Vec2::new(-1.0e5, offset), rb, speed);
        // A third robot runs into a round obstacle, a fourth into a wall.
        let centre = Vec2::new(0.0, 400.0);
        let obstacle = sim.spawn_circle_obstacle(centre, obstacle_radius);
        // Its line passes within 0.8 obstacle radii of the centre: it hits, head-on to glancing.
        let lane = Vec2::new(0.0, offset / 30.0 * 0.8 * obstacle_radius);
        let c = one_robot_swarm(
            &mut sim, "c", centre + lane - Vec2::new(start, 0.0), centre + lane + Vec2::new(1.0e5, 0.0), ra, speed,
        );
        let wall_at = Vec2::new(0.0, -400.0);
        let wall = sim.spawn_wall(wall_at, Vec2::new(20.0, 300.0));
        let d = one_robot_swarm(
            &mut sim, "d", wall_at - Vec2::new(start, 0.0), wall_at + Vec2::new(1.0e5, 0.0), rb, speed,
        );
        let w = World2 {
            robots: vec![(a, ra), (b, rb), (c, ra), (d, rb)],
            statics: vec![
                (obstacle, StaticShape::Circle { center: centre, radius: obstacle_radius }),
                (wall, StaticShape::Box { center: wall_at, half: Vec2::new(10.0, 150.0) }),
            ],
        };
        let steps = (start / (speed * DT)) as usize + 12;
        let record = run_recorded(&mut sim, &w, steps, substeps);
        // Pairs whose gap came within the band of the tolerance are left out of the
        // comparison (the recount cannot judge them); their steps were checked above.
        prop_assert!(record.band.len() <= 1, "{} pairs within the band", record.band.len());
        prop_assert_eq!(
            record.ledger_episodes(&sim, DT / substeps as f32),
            record.episodes()
        );
        // The robot driven head-on into the wall touches it (a glancing hit on the circle may
        // be resolved by Rapier's speculative contact before the gap is within the
        // tolerance: the recount then agrees there was none).
        prop_assert!(sim.ledger().counts.wall >= 1, "{:?}", sim.ledger().episodes);
    }
}

#[test]
fn clearance_and_contacts_match_brute_force_on_random_swarms() {
    // Four swarms of nine crossing through one another with no avoidance and a wall in the
    // way: the ledger's active pairs after every step are the brute-force ones, and the
    // clearance is the brute-force minimum over robots of different swarms.
    for seed in 0..3u64 {
        let mut rng = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
        let mut next = || {
            rng ^= rng << 13;
            rng ^= rng >> 7;
            rng ^= rng << 17;
            (rng >> 40) as f32 / (1u64 << 24) as f32
        };
        let mut sim = SwarmTestApp::new(DT);
        // Swarms that neither avoid each other nor the wall, and whose robots' repulsion is
        // averaged (weak), so that contacts of every kind happen for the oracle to check.
        let mut c = SwarmControllers::default();
        c.avoidance.system = Peaks::new(vec![-100.0, 0.0], vec![0.0, 0.0]).unwrap();
        c.obstacle.safe_distance = 0.0;
        c.internal.sum = PairSum::Mean;
        let mut w = World2::default();
        let mut swarm_of = Vec::new();
        for (k, (from, to)) in [
            (Vec2::new(200.0, 600.0), Vec2::new(1000.0, 600.0)),
            (Vec2::new(1000.0, 600.0), Vec2::new(200.0, 600.0)),
            (Vec2::new(600.0, 200.0), Vec2::new(600.0, 1000.0)),
            (Vec2::new(600.0, 1000.0), Vec2::new(600.0, 200.0)),
        ]
        .into_iter()
        .enumerate()
        {
            let radius = 5.0 + 7.0 * next();
            let positions: Vec<Vec2> = (0..9)
                .map(|i| {
                    from + Vec2::new((i % 3) as f32, (i / 3) as f32) * 40.0 - 40.0
                        + Vec2::new(next(), next()) * 4.0
                })
                .collect();
            let swarm = sim.spawn_swarm(
                SwarmSpec::new(format!("s{k}"), to)
                    .with_controllers(c.clone())
                    .with_robot(Robot {
                        radius,
                        max_speed: 80.0 + 80.0 * next(),
                        ..Robot::default()
                    })
                    .with_positions(positions),
            );
            for r in sim.robots(swarm) {
                w.robots.push((r, radius));
                swarm_of.push(swarm);
            }
        }
        let wall_at = Vec2::new(800.0, 800.0);
        let wall = sim.spawn_wall(wall_at, Vec2::new(30.0, 200.0));
        w.statics.push((wall, StaticShape::Box { center: wall_at, half: Vec2::new(15.0, 100.0) }));
        let (mut seen, mut deepest) = (0, Gaps::new());
        // Each swarm's smallest gap to the others over the run, by brute force.
        let mut swarm_best = std::collections::BTreeMap::<Entity, f64>::new();
        for step in 0..1500 {
            sim.step();
            seen +=
                checked_active(&sim, &w, &mut deepest, &format!("seed {seed}, step {step}")).len();
            assert_consistent(&sim);
            // Brute-force inter-swarm clearance.
            let mut best = f64::INFINITY;
            for i in 0..w.robots.len() {
                for j in i + 1..w.robots.len() {
                    if swarm_of[i] == swarm_of[j] {
                        continue;
                    }
                    let gap = sim
                        .position(w.robots[i].0)
                        .as_dvec2()
                        .distance(sim.position(w.robots[j].0).as_dvec2())
                        - f64::from(w.robots[i].1 + w.robots[j].1);
                    best = best.min(gap);
                    for swarm in [swarm_of[i], swarm_of[j]] {
                        let b = swarm_best.entry(swarm).or_insert(f64::INFINITY);
                        *b = b.min(gap);
                    }
                }
            }
            let c = sim.ledger().last_clearance.unwrap();
            if c.exact {
                assert!((f64::from(c.value) - best).abs() < 1e-3, "seed {seed}: {c:?} vs {best}");
            } else {
                assert!(best >= f64::from(c.value) - 1e-3, "seed {seed}: bound {c:?} vs {best}");
            }
        }
        let ledger = sim.ledger();
        assert_eq!(ledger.swarm_min_clearance.len(), 4);
        for (swarm, &best) in &swarm_best {
            let c = ledger.swarm_min_clearance[swarm];
            assert!(
                c.exact && (f64::from(c.value) - best).abs() < 1e-3,
                "seed {seed}: {c:?} vs {best}"
            );
        }
        assert!(seen > 0, "seed {seed}: the swarms never touched, the test shows nothing");
        assert!(sim.ledger().counts.inter > 0 && sim.ledger().counts.intra > 0);
    }
}

#[test]
fn a_tolerance_beyond_rapiers_prediction_raises_it_and_a_bad_one_is_refused() {
    let prediction = |sim: &mut SwarmTestApp| {
        let world = sim.world_mut();
        let mut q = world.query::<&RapierContextSimulation>();
        q.single(world).unwrap().integration_parameters.prediction_distance()
    };
    // The default tolerance (0.008 for radius 8) is within Rapier's prediction distance
    // (0.2 at the harness's length unit): it is left as it is, not lowered to the tolerance.
    let mut sim = SwarmTestApp::new(DT);
    sim.spawn_swarm(SwarmSpec::new("a", Vec2::ZERO).with_positions([Vec2::ZERO]));
    sim.step();
    assert!((prediction(&mut sim) - 0.2).abs() < 1e-6, "{}", prediction(&mut sim));

    let mut sim = SwarmTestApp::new(DT);
    sim.world_mut().insert_resource(ContactSettings { relative_tolerance: 0.1, ..default() });
    sim.spawn_swarm(SwarmSpec::new("a", Vec2::ZERO).with_positions([Vec2::ZERO]));
    sim.step();
    // Radius 8: a tolerance of 0.8, beyond the default 0.2.
    assert!(prediction(&mut sim) >= 0.8 - 1e-6, "{}", prediction(&mut sim));
    for bad in [f32::NAN, -0.5, f32::INFINITY] {
        sim.world_mut().resource_mut::<ContactSettings>().relative_tolerance = bad;
        sim.step();
        assert_eq!(sim.world().resource::<ContactSettings>().relative_tolerance, 1e-3, "{bad}");
    }
}

#[test]
fn a_robot_rushing_a_collider_from_close_by_is_seen_as_every_step_shows() {
    // A robot starting a few units to two radii from a block or a round obstacle, driven
    // into it at 150 to 1,200 units/s: its bound against the colliders must never start
    // above its true gap, whatever the gap when it was last measured.
    for (speed, gap) in [150.0, 600.0, 1200.0]
        .into_iter()
        .flat_map(|v| [2.5, 6.1, 9.7, 13.3, 17.9].map(move |g| (v, g)))
    {
        let mut sim = SwarmTestApp::new(DT);
        sim.world_mut().insert_resource(Steering::GoalOnly);
        let (block_at, half) = (Vec2::new(0.0, 300.0), Vec2::new(40.0, 25.0));
        let block = sim.spawn_wall(block_at, 2.0 * half);
        let (circle_at, circle_r) = (Vec2::new(0.0, -300.0), 30.0);
        let circle = sim.spawn_circle_obstacle(circle_at, circle_r);
        let start = |at: Vec2, surface: f32| at - Vec2::new(surface + 8.0 + gap, 0.0);
        let a = one_robot_swarm(
            &mut sim,
            "a",
            start(block_at, half.x),
            block_at + Vec2::new(1.0e5, 0.0),
            8.0,
            speed,
        );
        let b = one_robot_swarm(
            &mut sim,
            "b",
            start(circle_at, circle_r),
            circle_at + Vec2::new(1.0e5, 0.0),
            8.0,
            speed,
        );
        let w = World2 {
            robots: vec![(a, 8.0), (b, 8.0)],
            statics: vec![
                (block, StaticShape::Box { center: block_at, half }),
                (circle, StaticShape::Circle { center: circle_at, radius: circle_r }),
            ],
        };
        let steps = (gap / (speed * DT)) as usize + 6;
        let record = run_recorded(&mut sim, &w, steps, 1);
        let at = format!("speed {speed}, gap {gap}");
        assert!(record.band.is_empty(), "{at}: a gap within the band");
        assert_eq!(ledger_episodes(&sim, DT), record.episodes(), "{at}");
        let c = sim.ledger().counts;
        assert!(c.wall >= 1 && c.obstacle >= 1, "{at}: {c:?}");
    }
}

/// A swarm of one robot at `at` that stays there (its goal is where it is, and it is not
/// steered away from what comes near it).
fn resting_robot(sim: &mut SwarmTestApp, name: &str, at: Vec2) -> (Entity, Entity) {
    sim.world_mut().insert_resource(Steering::GoalOnly);
    let swarm = sim.spawn_swarm(SwarmSpec::new(name, at).with_positions([at]));
    (swarm, sim.robots(swarm)[0])
}

#[test]
fn a_robot_spawned_touching_a_wall_is_in_contact_after_the_first_step() {
    let mut sim = SwarmTestApp::new(DT);
    // The wall's face at x = 108, the robot's edge at 100 + 8.
    let wall = sim.spawn_wall(Vec2::new(118.0, 0.0), Vec2::new(20.0, 100.0));
    let (_, robot) = resting_robot(&mut sim, "r", Vec2::new(100.0, 0.0));
    sim.step();
    let ledger = sim.ledger();
    assert_eq!(ledger.counts.wall, 1, "{:?}", ledger.episodes);
    assert_eq!((ledger.episodes[0].robot, ledger.episodes[0].other), (robot, wall));
    assert_eq!(ledger.episodes[0].start_step, 1);
}

#[test]
fn the_clearance_is_exact_within_its_horizon_wherever_the_grid_falls() {
    // Two resting robots of radius 8 from different swarms, a gap just inside the horizon
    // apart, slid across the grid's cells: the clearance is exact at every offset. The
    // horizon is at least four radii (32) whatever the settings say, and an infinite one
    // measures every pair (and still hands the contact pass its touches).
    let cases = [(Some(0.0), 31.9), (Some(50.0), 49.9), (None, 99.9), (Some(f32::INFINITY), 900.0)];
    for (horizon, gap) in cases {
        for k in 0..12 {
            let mut sim = SwarmTestApp::new(DT);
            sim.world_mut()
                .insert_resource(ContactSettings { clearance_horizon: horizon, ..default() });
            let at = Vec2::new(7.3 * k as f32, 3.1 * k as f32);
            let (_, a) = resting_robot(&mut sim, "a", at);
            let (_, b) = resting_robot(&mut sim, "b", at + Vec2::new(16.0 + gap, 0.0));
            sim.step();
            let c = sim.ledger().last_clearance.unwrap();
            let what = format!("horizon {horizon:?}, offset {at}: {c:?}");
            assert!(c.exact && (c.value - gap).abs() < 1e-3, "{what}");
            assert_eq!(c.robots, Some((a.min(b), a.max(b))), "{what}");
        }
        // Just beyond the horizon only the bound is known.
        if horizon.is_some_and(f32::is_finite) {
            let mut sim = SwarmTestApp::new(DT);
            sim.world_mut()
                .insert_resource(ContactSettings { clearance_horizon: horizon, ..default() });
            resting_robot(&mut sim, "a", Vec2::ZERO);
            resting_robot(&mut sim, "b", Vec2::new(16.0 + gap + 0.2, 0.0));
            sim.step();
            let c = sim.ledger().last_clearance.unwrap();
            assert!(!c.exact && (c.value - gap).abs() < 0.2, "horizon {horizon:?}: {c:?}");
        }
    }
    // Robots of a quarter unit: the grid's cell is the horizon plus a diameter, however
    // small the robots (a pair just inside the horizon is in neighbouring cells).
    for k in 0..12 {
        let mut sim = SwarmTestApp::new(DT);
        sim.world_mut().insert_resource(Steering::GoalOnly);
        sim.world_mut()
            .insert_resource(ContactSettings { clearance_horizon: Some(50.0), ..default() });
        let at = Vec2::new(7.3 * k as f32, 3.1 * k as f32);
        for (name, p) in [("a", at), ("b", at + Vec2::new(0.5 + 49.9, 0.0))] {
            sim.spawn_swarm(
                SwarmSpec::new(name, p).with_positions([p]).with_robot(robot(0.25, 100.0)),
            );
        }
        sim.step();
        let c = sim.ledger().last_clearance.unwrap();
        assert!(c.exact && (c.value - 49.9).abs() < 1e-3, "robots of 0.25, offset {at}: {c:?}");
    }
    // A long swarm whose far end comes near another swarm: its covering disc, not its
    // first robot, decides which robots need the grid.
    let mut sim = SwarmTestApp::new(DT);
    let line: Vec<Vec2> = (0..11).map(|i| Vec2::new(40.0 * i as f32, 0.0)).collect();
    resting_robot(&mut sim, "b", Vec2::new(400.0 + 16.0 + 20.0, 0.0));
    sim.spawn_swarm(SwarmSpec::new("line", Vec2::new(200.0, 0.0)).with_positions(line));
    sim.step();
    let c = sim.ledger().last_clearance.unwrap();
    assert!(c.exact && (c.value - 20.0).abs() < 1e-3, "a long swarm: {c:?}");
    // Touching, with the infinite horizon: an inter-swarm contact.
    let mut sim = SwarmTestApp::new(DT);
    sim.world_mut()
        .insert_resource(ContactSettings { clearance_horizon: Some(f32::INFINITY), ..default() });
    resting_robot(&mut sim, "a", Vec2::ZERO);
    resting_robot(&mut sim, "b", Vec2::new(16.002, 0.0));
    sim.step();
    assert_eq!(sim.ledger().counts.inter, 1, "{:?}", sim.ledger().episodes);
}

#[test]
fn an_obstacle_moved_onto_a_resting_robot_is_a_contact_that_step() {
    let mut sim = SwarmTestApp::new(DT);
    let obstacle = sim.spawn_circle_obstacle(Vec2::new(600.0, 0.0), 20.0);
    let (_, robot) = resting_robot(&mut sim, "r", Vec2::new(100.0, 0.0));
    sim.run(30);
    assert_eq!(sim.ledger().counts.total(), 0);
    // The game moves the obstacle (a door, a platform) to touch the robot.
    sim.world_mut().get_mut::<Transform>(obstacle).unwrap().translation.x = 100.0 + 8.0 + 20.0;
    sim.step();
    let ledger = sim.ledger();
    assert_eq!(ledger.counts.obstacle, 1, "{:?}", ledger.episodes);
    assert_eq!(ledger.episodes[0].other, obstacle);
    assert_eq!(ledger.episodes[0].robot, robot);
    assert_eq!(ledger.episodes[0].start_step, 31);
}

#[test]
fn a_robot_joining_a_swarm_on_top_of_a_member_is_an_intra_contact_that_step() {
    let mut sim = SwarmTestApp::new(DT);
    let swarm = sim.spawn_swarm(
        SwarmSpec::new("s", Vec2::new(300.0, 300.0))
            .with_positions([Vec2::new(300.0, 300.0), Vec2::new(340.0, 300.0)]),
    );
    sim.run(30);
    assert_eq!(sim.ledger().counts.total(), 0);
    let member = sim.robots(swarm)[1];
    let at = sim.position(member) + Vec2::new(10.0, 0.0);
    let joined = sim
        .world_mut()
        .spawn((Robot::default(), MemberOf(swarm), Transform::from_xyz(at.x, at.y, 0.0)))
        .id();
    sim.step();
    let ledger = sim.ledger();
    assert_eq!(ledger.counts.intra, 1, "{:?}", ledger.episodes);
    let e = &ledger.episodes[0];
    assert_eq!((e.robot, e.other), (member.min(joined), member.max(joined)));
    assert_eq!(e.start_step, 31);
}

#[test]
fn a_games_moving_body_is_judged_at_its_post_step_position() {
    // A ball that is not a robot (a crate, a player) rolls into a resting robot: the pass
    // must see it where Rapier just put it (its `Transform`), not where it was before the
    // step (its `GlobalTransform` until propagation).
    let mut sim = SwarmTestApp::new(DT);
    let (_, robot) = resting_robot(&mut sim, "r", Vec2::new(400.0, 0.0));
    let ball = sim
        .world_mut()
        .spawn((
            RigidBody::Dynamic,
            Collider::ball(10.0),
            Velocity::linear(Vec2::new(300.0, 0.0)),
            GravityScale(0.0),
            Transform::from_xyz(200.0, 0.0, 0.0),
        ))
        .id();
    let mut first = None;
    for step in 1..=60 {
        sim.step();
        let centre = sim.world().get::<Transform>(ball).unwrap().translation.truncate();
        let gap = f64::from(centre.distance(sim.position(robot))) - 18.0;
        let active = sim.world().resource::<ActiveContacts>().episode(robot, ball).is_some();
        if (gap - 0.008).abs() > BAND {
            assert_eq!(active, gap <= 0.008, "step {step}: gap {gap}");
        }
        if active && first.is_none() {
            first = Some(step);
        }
    }
    assert!(first.is_some(), "the ball never touched the robot");
    assert_eq!(sim.ledger().counts.obstacle, 1, "{:?}", sim.ledger().episodes);
}

#[test]
fn robots_of_one_swarm_rushing_together_are_seen_as_every_step_shows() {
    // Two (then three) robots of the same swarm converge on their shared goal from about 20
    // or 100 units away at 150 to 1,200 units/s: the swarm's bound must shrink as fast as they
    // close in and never start above the true smallest gap, for swarms of any size (from 20
    // they start within a few radii, in cells the first search does not pair).
    for (speed, from) in [150.0, 300.0, 1200.0]
        .into_iter()
        .flat_map(|v| [19.1, 23.7, 27.3, 100.0, 103.3, 106.1, 109.7].map(move |d| (v, d)))
    {
        // At every alignment with whatever grid the pass uses.
        for (n, shift) in [2usize, 3].into_iter().flat_map(|n| (0..10).map(move |k| (n, k))) {
            let mut sim = SwarmTestApp::new(DT);
            sim.world_mut().insert_resource(Steering::GoalOnly);
            let goal = Vec2::new(480.0 + 3.3 * shift as f32, 500.0 + 1.7 * shift as f32);
            let starts: Vec<Vec2> = (0..n)
                .map(|k| {
                    goal + Vec2::from_angle(k as f32 * std::f32::consts::TAU / n as f32) * from
                })
                .collect();
            let swarm = sim.spawn_swarm(
                // Their centroid starts at the goal: no arrival, or they would hold.
                SwarmSpec::new("rush", goal)
                    .with_arrival_radius(-1.0)
                    .with_robot(robot(8.0, speed))
                    .with_controllers(constant_goal(speed))
                    .with_positions(starts.clone()),
            );
            let robots = sim.robots(swarm);
            for (&r, &p) in robots.iter().zip(&starts) {
                sim.world_mut().get_mut::<Velocity>(r).unwrap().linear =
                    (goal - p).normalize() * speed;
            }
            let w =
                World2 { robots: robots.iter().map(|&r| (r, 8.0)).collect(), statics: Vec::new() };
            let steps = (from / (speed * DT)) as usize + 8;
            let record = run_recorded(&mut sim, &w, steps, 1);
            let at = format!("speed {speed}, from {from}, {n} robots, goal {goal}");
            // Robots that come to rest pressed together may rest at the tolerance's edge:
            // those pairs are judged by when they first touched, the rest in full.
            let ledger = ledger_episodes(&sim, DT);
            assert_eq!(record.ledger_episodes(&sim, DT), record.episodes(), "{at}");
            let starts = record.first_touches();
            assert!(!starts.is_empty(), "{at}: the recount saw no touch");
            for (pair, step) in starts {
                let first = ledger.iter().find(|(p, ..)| *p == pair).map(|&(_, start, _)| start);
                assert_eq!(first, Some(step), "{at}: {pair:?}");
            }
            assert!(sim.ledger().counts.intra >= 1, "{at}: no contact");
        }
    }
}
