//! Generated cluttered scenes nobody tuned for: doorways one way and both ways, formations
//! through a gap in a wall, obstacle fields, corridors with a bend, obstacles that patrol
//! across the swarms' way. Only `name`, `time`,
//! `swarms` and `obstacles` are given, as most users write; each text is a function of its
//! family and seed.

/// A small deterministic generator (the tests must not depend on a rand crate's stream).
pub struct Lcg(u64);

impl Lcg {
    pub fn new(seed: u64) -> Self {
        Self(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }
    pub fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn range(&mut self, lo: usize, hi: usize) -> usize {
        lo + (self.next() * (hi - lo + 1) as f64) as usize % (hi - lo + 1)
    }
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

/// The scene families.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Family {
    /// One-robot swarms through a door in a wall, all the same way.
    DoorOneWay,
    /// One-robot swarms through a door in a wall, half each way.
    DoorBothWays,
    /// One swarm holding a formation through a gap in a wall.
    FormationGap,
    /// Swarms across a field of circles and rotated boxes.
    ObstacleField,
    /// Swarms along a corridor with a bend.
    Corridor,
    /// Swarms across the lanes of obstacles patrolling up and down.
    MovingObstacles,
}

impl Family {
    /// Every family.
    pub const ALL: [Family; 6] = [
        Family::DoorOneWay,
        Family::DoorBothWays,
        Family::FormationGap,
        Family::ObstacleField,
        Family::Corridor,
        Family::MovingObstacles,
    ];

    /// The family's scene for `seed`.
    pub fn scene(self, seed: u64) -> String {
        match self {
            Family::DoorOneWay => door_scene(seed, false),
            Family::DoorBothWays => door_scene(seed, true),
            Family::FormationGap => formation_gap_scene(seed),
            Family::ObstacleField => obstacle_field_scene(seed),
            Family::Corridor => corridor_scene(seed),
            Family::MovingObstacles => moving_obstacles_scene(seed),
        }
    }

    /// The shipped example's file name (`scenes/clutter/<stem>.ron`).
    pub fn file_stem(self) -> &'static str {
        match self {
            Family::DoorOneWay => "door_one_way",
            Family::DoorBothWays => "door_both_ways",
            Family::FormationGap => "formation_gap",
            Family::ObstacleField => "obstacle_field",
            Family::Corridor => "corridor",
            Family::MovingObstacles => "moving_obstacles",
        }
    }

    /// What the family's scenes show, for a shipped example's description.
    pub fn description(self) -> &'static str {
        match self {
            Family::DoorOneWay => "One-robot swarms cross a wall through one door, all one way.",
            Family::DoorBothWays => {
                "One-robot swarms cross a wall through one door, half from each side."
            }
            Family::FormationGap => {
                "A swarm holding a formation passes a gap in a wall off its straight line and \
                 re-forms."
            }
            Family::ObstacleField => "Swarms cross a field of circles and rotated boxes.",
            Family::Corridor => "Swarms follow a corridor round its bend.",
            Family::MovingObstacles => {
                "Swarms cross the lanes of obstacles that patrol up and down across their way."
            }
        }
    }
}

/// A wall across x = `x` (40 thick) over `0..height` with an opening `from..to` in y.
fn wall_with_opening(x: f64, height: f64, from: f64, to: f64) -> String {
    let below = format!("Rect(center: ({x:.1}, {:.1}), size: (40.0, {:.1}))", from / 2.0, from);
    let above = format!(
        "Rect(center: ({x:.1}, {:.1}), size: (40.0, {:.1}))",
        (to + height) / 2.0,
        height - to
    );
    format!("{below}, {above}")
}

/// 10 to 30 one-robot swarms (radius 6 to 8) cross a wall through one door 80 to 160 wide:
/// all from the left, or (`both`) half from each side.
pub fn door_scene(seed: u64, both: bool) -> String {
    let mut rng = Lcg::new(seed);
    let (w, h) = (1400.0, 1000.0);
    let n = rng.range(10, 30);
    let door = rng.uniform(80.0, 160.0);
    let centre = rng.uniform(350.0, 650.0);
    let radius = [6.0, 7.0, 8.0][rng.range(0, 2)];
    let spacing = 5.0 * radius;
    let columns = 4;
    let mut swarms = String::new();
    for k in 0..n {
        let from_right = both && k % 2 == 1;
        let j = if both { k / 2 } else { k };
        let (col, row) = ((j % columns) as f64, (j / columns) as f64);
        let y = h / 2.0 + (row - 3.0) * spacing + rng.uniform(-4.0, 4.0);
        let (sx, gx) = if from_right {
            (w - 150.0 - col * spacing, 150.0 + col * spacing)
        } else {
            (150.0 + col * spacing, w - 150.0 - col * spacing)
        };
        let gy = h / 2.0 + (row - 3.0) * spacing;
        swarms += &format!(
            "(name: \"r{k}\", robots: 1, spawn: Points([({sx:.1}, {y:.1})]), goal: ({gx:.1}, {gy:.1}), robot: (radius: {radius})),\n"
        );
    }
    let kind = if both { "both-ways" } else { "one-way" };
    format!(
        "(name: \"door-{kind}-{seed}\", world: (size: ({w}, {h})), time: (duration: 300.0),\n swarms: [\n{swarms}],\n obstacles: [{}])",
        wall_with_opening(w / 2.0, h, centre - door / 2.0, centre + door / 2.0)
    )
}

/// One swarm of 5 to 10 robots holding a formation (each kind in turn) crosses a wall
/// through a gap 150 to 300 wide, off its straight line.
pub fn formation_gap_scene(seed: u64) -> String {
    let mut rng = Lcg::new(seed);
    let (w, h) = (1400.0, 1000.0);
    let n = rng.range(5, 10);
    let gap = rng.uniform(150.0, 300.0);
    let centre = rng.uniform(300.0, 700.0);
    let kinds = ["Ring", "Line(angle: 90.0)", "Wedge(angle: 60.0)", "Lattice", "Line(angle: 0.0)"];
    let formation = kinds[(seed as usize) % kinds.len()];
    let (sy, gy) = (rng.uniform(250.0, 750.0), rng.uniform(250.0, 750.0));
    format!(
        "(name: \"formation-gap-{seed}\", world: (size: ({w}, {h})), time: (duration: 300.0),\n swarms: [(name: \"f\", robots: {n}, spawn: Disc(center: (250.0, {sy:.1}), radius: 60.0), goal: (1150.0, {gy:.1}), formation: {formation})],\n obstacles: [{}])",
        wall_with_opening(w / 2.0, h, centre - gap / 2.0, centre + gap / 2.0)
    )
}

/// 2 to 6 swarms of 4 to 30 robots cross a field of 8 to 30 circles and rotated boxes from
/// their side of the world to the opposite one.
pub fn obstacle_field_scene(seed: u64) -> String {
    let mut rng = Lcg::new(seed);
    let (w, h) = (1600.0, 1600.0);
    let count = rng.range(8, 30);
    let mut obstacles = Vec::new();
    let mut placed: Vec<(f64, f64, f64)> = Vec::new();
    let mut tries = 0;
    while obstacles.len() < count && tries < 2000 {
        tries += 1;
        let (x, y) = (rng.uniform(450.0, 1150.0), rng.uniform(450.0, 1150.0));
        let size = rng.uniform(20.0, 60.0);
        // Room between obstacles for a swarm's robots to pass two abreast.
        if placed
            .iter()
            .any(|&(px, py, ps)| ((px - x).powi(2) + (py - y).powi(2)).sqrt() < ps + size + 90.0)
        {
            continue;
        }
        placed.push((x, y, size * 1.5));
        obstacles.push(if rng.range(0, 1) == 0 {
            format!("Circle(center: ({x:.1}, {y:.1}), radius: {size:.1})")
        } else {
            let angle = rng.uniform(0.0, 90.0);
            format!(
                "Rect(center: ({x:.1}, {y:.1}), size: ({:.1}, {:.1}), angle: {angle:.1})",
                2.0 * size,
                size
            )
        });
    }
    let swarms = rng.range(2, 6);
    let mut text = String::new();
    for i in 0..swarms {
        let n = rng.range(4, 30);
        let a = std::f64::consts::TAU * i as f64 / swarms as f64 + rng.uniform(-0.2, 0.2);
        let ring = 650.0;
        let (cx, cy) = (w / 2.0 + ring * a.cos(), h / 2.0 + ring * a.sin());
        let (gx, gy) = (w / 2.0 - ring * a.cos(), h / 2.0 - ring * a.sin());
        text += &format!(
            "(name: \"s{i}\", robots: {n}, spawn: Disc(center: ({cx:.1}, {cy:.1}), radius: {:.1}), goal: ({gx:.1}, {gy:.1})),\n",
            20.0 * (n as f64).sqrt()
        );
    }
    format!(
        "(name: \"field-{seed}\", world: (size: ({w}, {h})), time: (duration: 300.0),\n swarms: [\n{text}],\n obstacles: [{}])",
        obstacles.join(", ")
    )
}

/// A corridor 200 to 300 wide with a bend: in along the bottom, up through an opening at
/// the far end of a wall, back along the top. 1 to 3 swarms of 4 to 12 robots.
pub fn corridor_scene(seed: u64) -> String {
    let mut rng = Lcg::new(seed);
    let width = rng.uniform(200.0, 300.0);
    let (w, h) = (1400.0, 2.0 * width + 40.0);
    // The middle wall from the left edge to `w - width`: the bend is at the right.
    let mid = format!(
        "Rect(center: ({:.1}, {:.1}), size: ({:.1}, 40.0))",
        (w - width) / 2.0,
        h / 2.0,
        w - width
    );
    let swarms = rng.range(1, 3);
    let mut text = String::new();
    for i in 0..swarms {
        let n = rng.range(4, 12);
        let x = 150.0 + 160.0 * i as f64;
        text += &format!(
            "(name: \"s{i}\", robots: {n}, spawn: Disc(center: ({x:.1}, {:.1}), radius: {:.1}), goal: ({x:.1}, {:.1})),\n",
            width / 2.0,
            15.0 * (n as f64).sqrt(),
            h - width / 2.0
        );
    }
    format!(
        "(name: \"corridor-{seed}\", world: (size: ({w}, {h:.1})), time: (duration: 300.0),\n swarms: [\n{text}],\n obstacles: [{mid}])"
    )
}

/// 1 to 3 swarms of 4 to 12 robots cross from left to right the lanes of 3 to 5 obstacles
/// (discs of radius 20 to 45, or boxes) that patrol up and down the whole field at 20 to 90
/// units a second (the robots' top speed is 60), each from its own place along its lane.
pub fn moving_obstacles_scene(seed: u64) -> String {
    let mut rng = Lcg::new(seed);
    let (w, h) = (1400.0, 1000.0);
    let movers = rng.range(3, 5);
    let lanes = 600.0 / (movers as f64);
    let mut obstacles = Vec::new();
    for k in 0..movers {
        let x = 400.0 + lanes * (k as f64 + 0.5) + rng.uniform(-10.0, 10.0);
        let size = rng.uniform(20.0, 45.0);
        let speed = rng.uniform(20.0, 90.0);
        let (top, bottom) = (h - 60.0 - size, 60.0 + size);
        let y = rng.uniform(bottom, top);
        let motion = format!(
            "motion: Patrol(points: [({x:.1}, {top:.1}), ({x:.1}, {bottom:.1})], speed: {speed:.1})"
        );
        obstacles.push(if rng.range(0, 1) == 0 {
            format!("Circle(center: ({x:.1}, {y:.1}), radius: {size:.1}, {motion})")
        } else {
            format!(
                "Rect(center: ({x:.1}, {y:.1}), size: ({size:.1}, {:.1}), {motion})",
                2.0 * size
            )
        });
    }
    let swarms = rng.range(1, 3);
    let mut text = String::new();
    for i in 0..swarms {
        let n = rng.range(4, 12);
        let y = h * (i as f64 + 0.5) / swarms as f64 + rng.uniform(-40.0, 40.0);
        let gy = h * (i as f64 + 0.5) / swarms as f64 + rng.uniform(-40.0, 40.0);
        text += &format!(
            "(name: \"s{i}\", robots: {n}, spawn: Disc(center: (200.0, {y:.1}), radius: {:.1}), goal: (1200.0, {gy:.1})),\n",
            15.0 * (n as f64).sqrt()
        );
    }
    format!(
        "(name: \"moving-{seed}\", world: (size: ({w}, {h})), time: (duration: 300.0),\n swarms: [\n{text}],\n obstacles: [{}])",
        obstacles.join(", ")
    )
}
