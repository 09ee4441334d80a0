//! From a parsed [`SceneFile`] to a validated [`SwarmScene`]: defaults and overrides applied,
//! every problem collected.

use std::path::Path;

use crate::dim::{Coords, Vect, show, show_1, show_extent};

#[cfg(not(feature = "dim3"))]
use super::Motion;
#[cfg(not(feature = "dim3"))]
use super::layout;
use super::{
    ActuationSpec, ControllersSpec, ObstacleSpec, PairSpec, Problem, Profile, RobotSpec,
    SceneError, SceneFile, SplitMix64, TimeSpec, WorldSpec,
};
use crate::fuzzy::FuzzySpec;
use crate::model::{Formation, PairSum, SwarmControllers};
use crate::plugin::{Robot, Steering, SwarmColor};

/// The largest scene file read (a scene that size would already be far beyond the robot
/// limit).
pub const MAX_FILE_BYTES: u64 = 16 * 1024 * 1024;

/// The most robots a scene may have unless the caller allows more.
pub const DEFAULT_MAX_ROBOTS: usize = 20_000;

/// A validated scene, with defaults and overrides applied and start positions laid out.
///
/// With the `asset` feature it is a Bevy [`Asset`](bevy::asset::Asset): see
/// [`SwarmScenePlugin`](super::SwarmScenePlugin).
#[derive(Debug, Clone)]
#[cfg_attr(feature = "asset", derive(bevy::asset::Asset, bevy::reflect::TypePath))]
pub struct SwarmScene {
    /// Scene name.
    pub name: String,
    /// Description.
    pub description: String,
    /// The field.
    pub world: WorldSpec,
    /// Time stepping.
    pub time: TimeSpec,
    /// The seed.
    pub seed: u64,
    /// The scene-level controllers (the crate's defaults under the scene's overrides);
    /// swarms may override them further.
    pub controllers: SwarmControllers,
    /// The swarms.
    pub swarms: Vec<SceneSwarm>,
    /// The obstacles.
    pub obstacles: Vec<ObstacleSpec>,
    /// What steers the robots around each other.
    pub controller: Steering,
    /// The model its defaults came from.
    pub profile: Profile,
    /// How the commanded velocity moves the robots, where the scene (or its profile) says;
    /// `None` leaves the app's [`Actuation`](crate::plugin::Actuation).
    pub actuation: Option<crate::plugin::Actuation>,
    /// Whether routes are planned round obstacles, where the scene (or its profile) says;
    /// `None` leaves the app's [`RoutingSettings`](crate::plugin::RoutingSettings).
    pub routing: Option<bool>,
    /// Errors on what robots perceive and do, with the scene's seed
    /// ([`Noise`](crate::plugin::Noise)).
    pub noise: crate::plugin::Noise,
    /// How far each start position was moved at random (`noise.start`; 0: not at all).
    pub start_jitter: f32,
    /// How far robots sense ([`Sensing`](crate::plugin::Sensing); unlimited by default).
    pub sensing: crate::plugin::Sensing,
}

/// One swarm of a validated scene.
#[derive(Debug, Clone)]
pub struct SceneSwarm {
    /// Name.
    pub name: String,
    /// RGB colour.
    pub color: [u8; 3],
    /// Goal.
    pub goal: Vect,
    /// Points to pass, in order, before the goal.
    pub waypoints: Vec<Vect>,
    /// The shape it holds, if any.
    pub formation: Option<Formation>,
    /// Arrival radius.
    pub arrival_radius: f32,
    /// The robot every member is.
    pub robot: Robot,
    /// Controllers after defaults and overrides.
    pub controllers: SwarmControllers,
    /// The start layout as the file gives it.
    pub spawn: super::Spawn,
    /// Start positions (the layout's, moved by the scene's `noise.start`).
    pub positions: Vec<Vect>,
}

pub(crate) struct Checker<'a> {
    text: &'a str,
    problems: Vec<Problem>,
    /// Reads a controller file the scene names.
    read: &'a dyn Fn(&Path) -> Result<String, String>,
}

/// How [`SwarmScene::load_with`] and [`SwarmScene::parse_with`] read a scene file (as Bevy's
/// `load_with_settings` takes its settings): `SceneOptions { seed: Some(3),
/// ..SceneOptions::default() }`.
#[derive(Clone, Copy)]
pub struct SceneOptions<'a> {
    /// Refuse scenes with more robots than this (default [`DEFAULT_MAX_ROBOTS`]).
    pub max_robots: usize,
    /// Replaces the file's `seed` before the seeded spawns are laid out.
    pub seed: Option<u64>,
    /// Changes the parsed file before it is validated (after `seed`), as a sweep's varied
    /// fields or `--set` do; its error is reported against the file.
    pub edit: Option<&'a EditScene<'a>>,
    /// Gives the `Fis` / `Fll` controller files by their paths as the scene writes them (the
    /// asset loader reads them through the asset server); default: the files beside the scene.
    pub read: Option<&'a ReadFile<'a>>,
}

/// [`SceneOptions::edit`]: a change to the parsed file, or why it cannot be made.
pub type EditScene<'a> = dyn Fn(&mut SceneFile) -> Result<(), String> + 'a;

/// [`SceneOptions::read`]: a controller file's text by its path as the scene writes it.
pub type ReadFile<'a> = dyn Fn(&Path) -> Result<String, String> + 'a;

impl Default for SceneOptions<'_> {
    fn default() -> Self {
        Self { max_robots: DEFAULT_MAX_ROBOTS, seed: None, edit: None, read: None }
    }
}

impl std::fmt::Debug for SceneOptions<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SceneOptions")
            .field("max_robots", &self.max_robots)
            .field("seed", &self.seed)
            .field("edit", &self.edit.map(|_| "…"))
            .field("read", &self.read.map(|_| "…"))
            .finish()
    }
}

/// A scene file's bytes as text: at most [`MAX_FILE_BYTES`], UTF-8.
pub(crate) fn scene_text(bytes: Vec<u8>, path: &Path) -> Result<String, SceneError> {
    if bytes.len() as u64 > MAX_FILE_BYTES {
        return Err(too_large(path, bytes.len() as u64));
    }
    String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        SceneError::whole_file(
            path,
            format!("is not UTF-8 text (byte {at} is invalid): not a scene file"),
        )
    })
}

/// How scene files are read: optional fields written bare (`radius: 10.0`, not
/// `Some(10.0)`), and `Orca(time_horizon: 3.0)` rather than `Orca((time_horizon: 3.0))`.
fn ron_options() -> ron::Options {
    ron::Options::default()
        .with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME)
        .with_default_extension(ron::extensions::Extensions::UNWRAP_VARIANT_NEWTYPES)
}

impl Checker<'_> {
    /// Records a problem, locating `key` in the file (after `anchor`, the swarm's name, when
    /// given) to report a line.
    pub(crate) fn problem(
        &mut self,
        anchor: Option<&str>,
        key: &str,
        field: String,
        message: String,
    ) {
        let start = anchor.and_then(|a| self.text.find(&format!("\"{a}\"")));
        self.problem_after(start, key, field, message);
    }

    /// Records a problem, locating `key` in the file after byte `start` (where given).
    pub(crate) fn problem_after(
        &mut self,
        start: Option<usize>,
        key: &str,
        field: String,
        message: String,
    ) {
        let from = start.unwrap_or(0);
        // The field itself, not one whose name ends in it (`safe_distance:` for `distance`).
        let text = self.text;
        let own = |i: &usize| !text[..*i].ends_with(|c: char| c.is_alphanumeric() || c == '_');
        let pattern = format!("{key}:");
        let mut keys = text[from..].match_indices(&pattern).map(|(i, _)| from + i);
        let at = keys.find(own).or(start);
        let (line, column) = match at {
            Some(at) => {
                let before = &self.text[..at];
                let line = before.matches('\n').count() + 1;
                let column = at - before.rfind('\n').map_or(0, |i| i + 1) + 1;
                (Some(line), Some(column))
            }
            None => (None, None),
        };
        let problem = Problem { line, column, field, message };
        // A scene-wide value every swarm inherits is one problem, not one per swarm.
        if !self.problems.contains(&problem) {
            self.problems.push(problem);
        }
    }

    pub(crate) fn positive(&mut self, anchor: Option<&str>, path: &str, key: &str, value: f32) {
        if !value.is_finite() {
            self.problem(anchor, key, path.into(), format!("must be a finite number, got {value}"));
        } else if value <= 0.0 {
            self.problem(anchor, key, path.into(), format!("must be greater than 0, got {value}"));
        }
    }

    pub(crate) fn finite(&mut self, anchor: Option<&str>, path: &str, key: &str, values: &[f32]) {
        if let Some(v) = values.iter().find(|v| !v.is_finite()) {
            self.problem(anchor, key, path.into(), format!("must be finite numbers, got {v}"));
        }
    }
}

fn merge_robot(base: Robot, spec: &RobotSpec) -> Robot {
    Robot {
        radius: spec.radius.unwrap_or(base.radius),
        mass: spec.mass.unwrap_or(base.mass),
        max_speed: spec.max_speed.unwrap_or(base.max_speed),
        max_force: spec.max_force.unwrap_or(base.max_force),
        response_time: spec.response_time.unwrap_or(base.response_time),
        linear_damping: base.linear_damping,
    }
}

/// Applies overrides over `base`; a fuzzy system that fails to build is a problem.
fn merge_controllers(
    base: &(SwarmControllers, f32),
    spec: &ControllersSpec,
    anchor: Option<&str>,
    prefix: &str,
    checker: &mut Checker,
) -> (SwarmControllers, f32) {
    let (mut c, mut arrival) = base.clone();
    let build = |sets: &Option<FuzzySpec>, system: &str, checker: &mut Checker| {
        let read = checker.read;
        sets.as_ref().and_then(|s| match s.build_with(read) {
            Ok(p) => Some(p),
            Err(e) => {
                let path = format!("{prefix}controllers.{system}.sets");
                checker.problem(anchor, "sets", path, e.to_string());
                None
            }
        })
    };
    if let Some(p) = build(&spec.internal.sets, "internal", checker) {
        c.internal.system = p;
    }
    if let Some(p) = build(&spec.goal.sets, "goal", checker) {
        c.goal.system = p;
    }
    if let Some(p) = build(&spec.avoidance.sets, "avoidance", checker) {
        c.avoidance.system = p;
    }
    if let Some(p) = build(&spec.obstacle.sets, "obstacle", checker) {
        c.obstacle.system = p;
    }
    if let Some(d) = spec.internal.desired_distance {
        checker.positive(
            anchor,
            &format!("{prefix}controllers.internal.desired_distance"),
            "desired_distance",
            d,
        );
        c.internal.desired_distance = d;
    }
    match (spec.internal.sum, spec.internal.normalize) {
        (Some(_), Some(_)) => checker.problem(
            anchor,
            "normalize",
            format!("{prefix}controllers.internal.normalize"),
            "give `sum` or its older spelling `normalize`, not both".into(),
        ),
        (Some(sum), None) => c.internal.sum = sum,
        (None, Some(true)) => c.internal.sum = PairSum::Mean,
        (None, Some(false)) => c.internal.sum = PairSum::Sum,
        (None, None) => {}
    }
    if let Some(hold) = spec.goal.hold_at_goal {
        c.goal.hold_at_goal = hold;
    }
    if let Some(r) = spec.goal.arrival_radius {
        checker.positive(
            anchor,
            &format!("{prefix}controllers.goal.arrival_radius"),
            "arrival_radius",
            r,
        );
        arrival = r;
    }
    let safe_distance = |system: &str, d: f32, checker: &mut Checker| {
        if !d.is_finite() || d.is_sign_negative() {
            let path = format!("{prefix}controllers.{system}.safe_distance");
            let message = format!("must be a finite number ≥ 0, got {d}");
            checker.problem(anchor, "safe_distance", path, message);
        }
        d
    };
    if let Some(d) = spec.avoidance.safe_distance {
        c.avoidance.safe_distance = safe_distance("avoidance", d, checker);
        if spec.avoidance.pair.is_none() {
            c.avoidance.pair = None;
        }
    }
    match &spec.avoidance.pair {
        None => {}
        Some(PairSpec::Fixed) => c.avoidance.pair = None,
        Some(PairSpec::Scaled { swarm, swarm_speed, robot, closing_time }) => {
            let mut pair = c.avoidance.pair.unwrap_or_else(crate::defaults::pair_distance);
            let fields = [
                ("swarm", swarm, &mut pair.swarm),
                ("swarm_speed", swarm_speed, &mut pair.swarm_speed),
                ("robot", robot, &mut pair.robot),
                ("closing_time", closing_time, &mut pair.closing_time),
            ];
            for (key, given, value) in fields {
                let Some(v) = *given else { continue };
                // −0.0 is refused with the negatives: where a sign decides (a swarm speed
                // of 0 means "always in full"), −0.0 would read as neither.
                if !v.is_finite() || v.is_sign_negative() {
                    let path = format!("{prefix}controllers.avoidance.pair.{key}");
                    let message = format!("must be a finite number ≥ 0, got {v}");
                    checker.problem(anchor, key, path, message);
                }
                *value = v;
            }
            c.avoidance.pair = Some(pair);
        }
    }
    if spec.obstacle.pair.is_some() {
        let path = format!("{prefix}controllers.obstacle.pair");
        let message = "a pair rule is for the avoidance between swarms; an obstacle's \
                       safe distance is one gap for every robot"
            .to_string();
        checker.problem(anchor, "pair", path, message);
    }
    if let Some(d) = spec.obstacle.safe_distance {
        c.obstacle.safe_distance = safe_distance("obstacle", d, checker);
    }
    if spec.avoidance.lookahead.is_some() {
        let path = format!("{prefix}controllers.avoidance.lookahead");
        let message = "a look-ahead is for moving obstacles; between swarms the pair rule \
                       counts the closing speed"
            .to_string();
        checker.problem(anchor, "lookahead", path, message);
    }
    if let Some(t) = spec.obstacle.lookahead {
        if !t.is_finite() || t.is_sign_negative() {
            let path = format!("{prefix}controllers.obstacle.lookahead");
            let message = format!("must be a finite number ≥ 0, got {t}");
            // The obstacle's `lookahead:`, not the avoidance's before it.
            let start = obstacle_spec_start(anchor, checker.text);
            checker.problem_after(start, "lookahead", path, message);
        }
        c.obstacle.lookahead = t;
    }
    if let Some(p) = spec.avoidance.passing {
        c.avoidance.passing = p;
    }
    if let Some(d) = spec.avoidance.distance {
        c.avoidance.distance = d;
    }
    if spec.obstacle.distance.is_some() {
        let path = format!("{prefix}controllers.obstacle.distance");
        let message = "a swarm distance rule is for the avoidance between swarms; an \
                       obstacle's gap is measured from each robot's body"
            .to_string();
        let start = obstacle_spec_start(anchor, checker.text);
        checker.problem_after(start, "distance", path, message);
    }
    if let Some(p) = spec.obstacle.passing {
        c.obstacle.passing = p;
    }
    (c, arrival)
}

/// Where the `obstacle:` controller of the swarm named `anchor` (or the file's first) starts
/// in `text`, so a field of it is not found in the avoidance's before it.
fn obstacle_spec_start(anchor: Option<&str>, text: &str) -> Option<usize> {
    let from = anchor.and_then(|a| text.find(&format!("\"{a}\""))).unwrap_or(0);
    text[from..].find("obstacle:").map(|i| from + i)
}

fn parse_color(text: &str) -> Option<[u8; 3]> {
    let hex = text.strip_prefix('#')?;
    if hex.len() != 6 || !hex.is_ascii() {
        return None;
    }
    let byte = |i: usize| u8::from_str_radix(&hex[i..i + 2], 16).ok();
    Some([byte(0)?, byte(2)?, byte(4)?])
}

#[cfg(not(feature = "dim3"))]
fn convex(points: &[(f32, f32)]) -> bool {
    let n = points.len();
    let mut sign = 0.0f32;
    for i in 0..n {
        let (a, b, c) = (points[i], points[(i + 1) % n], points[(i + 2) % n]);
        let cross = (b.0 - a.0) * (c.1 - b.1) - (b.1 - a.1) * (c.0 - b.0);
        if cross.abs() > 1e-6 {
            if sign != 0.0 && cross.signum() != sign {
                return false;
            }
            sign = cross.signum();
        }
    }
    sign != 0.0
}

/// The error of a file over [`MAX_FILE_BYTES`].
fn too_large(path: &Path, len: u64) -> SceneError {
    SceneError::whole_file(
        path,
        format!(
            "is {len} bytes, more than the {MAX_FILE_BYTES} bytes (16 MiB) a scene file may have"
        ),
    )
}

impl SwarmScene {
    /// What may make the run's contacts unreliable without being an error: a robot that can
    /// travel more than its radius in one physics step (`max_speed · dt / substeps`) may
    /// cross another robot between two steps, where no contact check sees it. Each warning
    /// names the swarm and the `time.substeps` that would fix it; robots with no top speed
    /// (the paper profile's) are named too.
    pub fn warnings(&self) -> Vec<String> {
        let (dt, substeps) = (self.time.dt, self.time.substeps.max(1));
        let mut out = Vec::new();
        for swarm in &self.swarms {
            let r = &swarm.robot;
            let travel = r.max_speed * dt / substeps as f32;
            if r.max_speed == f32::INFINITY {
                out.push(format!(
                    "warning: swarm \"{}\": robots have no top speed (the paper profile; set \
                     `robot.max_speed` for one): the runner cannot say whether they pass \
                     through each other between steps (Rapier's CCD is on for them)",
                    swarm.name
                ));
            } else if r.radius > 0.0 && travel > r.radius {
                let needed = (r.max_speed * dt / r.radius).ceil() as u64;
                out.push(format!(
                    "warning: swarm \"{}\": robots may travel {travel:.2} units in one physics \
                     step (max_speed {} × dt {dt} / substeps {substeps}), more than their \
                     radius {}: they can pass through each other between steps unseen; set \
                     `time.substeps: {needed}` (or more)",
                    swarm.name, r.max_speed, r.radius
                ));
            }
            out.extend(self.held_off(swarm));
        }
        out
    }

    /// Warnings for the goal and waypoints of `swarm` that a robot cannot reach at rest:
    /// where a robot centred on the point would be within the obstacle force's safe distance
    /// of an obstacle or a wall, the force holds it off.
    fn held_off(&self, swarm: &SceneSwarm) -> Vec<String> {
        let (r, safe) = (swarm.robot.radius, swarm.controllers.obstacle.safe_distance);
        let size = Vect::from(self.world.size);
        let points = std::iter::once(("goal".to_string(), swarm.goal)).chain(
            swarm.waypoints.iter().enumerate().map(|(k, &p)| (format!("waypoints[{k}]"), p)),
        );
        let mut out = Vec::new();
        for (field, p) in points {
            let mut near: Vec<(String, f32)> = self
                .obstacles
                .iter()
                .enumerate()
                .map(|(i, o)| (format!("obstacles[{i}]"), obstacle_gap(o, p)))
                .collect();
            if self.world.has_walls() {
                let wall = p.min_element().min((size - p).min_element());
                near.push(("the wall".to_string(), wall));
            }
            for (what, gap) in near {
                if gap - r < safe {
                    out.push(format!(
                        "warning: swarm \"{}\": its {field} {} is {gap:.1} from {what}'s \
                         surface, closer than a robot's radius {r} plus the obstacle force's safe \
                         distance {safe}: a robot is held off it and cannot rest there",
                        swarm.name,
                        show(p)
                    ));
                }
            }
        }
        out
    }

    /// Reads and validates a scene file, with [`SceneOptions`]' defaults.
    pub fn load(path: impl AsRef<Path>) -> Result<SwarmScene, SceneError> {
        Self::load_with(path, &SceneOptions::default())
    }

    /// Reads and validates a scene file as `options` say: a robot limit, a seed replacing the
    /// file's, an edit of the parsed file before it is validated, where its controller files
    /// come from.
    pub fn load_with(
        path: impl AsRef<Path>,
        options: &SceneOptions,
    ) -> Result<SwarmScene, SceneError> {
        let path = path.as_ref();
        if let Ok(meta) = std::fs::metadata(path)
            && meta.len() > MAX_FILE_BYTES
        {
            return Err(too_large(path, meta.len()));
        }
        let bytes = std::fs::read(path)
            .map_err(|e| SceneError::whole_file(path, format!("cannot read the file: {e}")))?;
        let text = scene_text(bytes, path)?;
        Self::parse_with(&text, path, options)
    }

    /// Parses and validates scene text, with [`SceneOptions`]' defaults; `file` names it in
    /// errors, and its controller files are read relative to it.
    pub fn parse(text: &str, file: impl AsRef<Path>) -> Result<SwarmScene, SceneError> {
        Self::parse_with(text, file, &SceneOptions::default())
    }

    /// [`parse`](Self::parse) as `options` say (see [`load_with`](Self::load_with)).
    pub fn parse_with(
        text: &str,
        file: impl AsRef<Path>,
        options: &SceneOptions,
    ) -> Result<SwarmScene, SceneError> {
        let file = file.as_ref();
        let dir = file.parent().unwrap_or(Path::new("")).to_path_buf();
        let beside = move |path: &Path| -> Result<String, String> {
            let at = dir.join(path);
            std::fs::read_to_string(&at)
                .map_err(|e| format!("{}: cannot read the file: {e}", at.display()))
        };
        let read = options.read.unwrap_or(&beside);
        Self::parse_reading(text, file, options, read)
    }

    /// The controller files (`Fis`, `Fll`) a scene's text names, as written; none when it does
    /// not parse (its errors come when it is loaded).
    pub fn controller_files(text: &str) -> Vec<std::path::PathBuf> {
        let Ok(parsed) = ron_options().from_str::<SceneFile>(text) else { return Vec::new() };
        let of = |c: &ControllersSpec| {
            [&c.internal.sets, &c.goal.sets, &c.avoidance.sets, &c.obstacle.sets]
                .into_iter()
                .filter_map(|s| s.as_ref().and_then(|s| s.file()).map(Path::to_path_buf))
                .collect::<Vec<_>>()
        };
        let mut files = of(&parsed.controllers);
        for swarm in &parsed.swarms {
            files.extend(of(&swarm.controllers));
        }
        files.sort();
        files.dedup();
        files
    }

    fn parse_reading(
        text: &str,
        file: &Path,
        options: &SceneOptions,
        read: &dyn Fn(&Path) -> Result<String, String>,
    ) -> Result<SwarmScene, SceneError> {
        if text.trim().is_empty() {
            return Err(SceneError::single(
                file,
                Problem {
                    line: Some(1),
                    column: Some(1),
                    field: String::new(),
                    message: "the file is empty: a scene needs at least `name` and `swarms`".into(),
                },
            ));
        }
        let mut parsed: SceneFile = ron_options().from_str(text).map_err(|e| {
            SceneError::single(
                file,
                Problem {
                    line: Some(e.span.start.line),
                    column: Some(e.span.start.col),
                    field: String::new(),
                    message: e.code.to_string(),
                },
            )
        })?;
        if let Some(seed) = options.seed {
            parsed.seed = seed;
        }
        if let Some(edit) = options.edit {
            edit(&mut parsed).map_err(|message| SceneError::whole_file(file, message))?;
        }
        Self::resolve(parsed, text, file, options.max_robots, read)
    }

    fn resolve(
        f: SceneFile,
        text: &str,
        file: &Path,
        max_robots: usize,
        read: &dyn Fn(&Path) -> Result<String, String>,
    ) -> Result<SwarmScene, SceneError> {
        let mut ck = Checker { text, problems: Vec::new(), read };
        check_header(&f, max_robots, &mut ck);
        let paper = f.profile == Profile::Paper;
        let actuation = match f.actuation {
            Some(ActuationSpec::Tracking) => Some(crate::plugin::Actuation::Tracking),
            Some(ActuationSpec::Direct { gain }) => {
                ck.positive(None, "actuation", "actuation", gain);
                Some(crate::plugin::Actuation::Direct { gain })
            }
            Some(ActuationSpec::Velocity) => Some(crate::plugin::Actuation::Velocity),
            None => paper.then_some(crate::plugin::Actuation::Velocity),
        };
        let profile_robot = match paper {
            true => crate::defaults::paper_robot(),
            false => crate::defaults::robot(),
        };
        let base_robot = merge_robot(profile_robot, &f.robot);
        let profile_controllers = match paper {
            true => crate::defaults::paper_controllers(),
            false => crate::defaults::controllers(),
        };
        let base = (profile_controllers, crate::defaults::ARRIVAL_RADIUS);
        let base = merge_controllers(&base, &f.controllers, None, "", &mut ck);
        let mut rng = SplitMix64::new(f.seed);
        let swarms: Vec<SceneSwarm> = (f.swarms.iter().enumerate())
            .map(|(i, s)| {
                resolve_swarm(i, s, &f, (&base, base_robot), max_robots, &mut rng, &mut ck)
            })
            .collect();
        let noise = check_noise(&f, &mut ck);
        let sensing = check_sensing(&f, &mut ck);
        #[cfg(not(feature = "dim3"))]
        check_obstacles(&f.obstacles, &mut ck);
        #[cfg(feature = "dim3")]
        super::space::check_obstacles(&f.obstacles, &mut ck);
        check_goals_clear_of_obstacles(&swarms, &f.obstacles, &mut ck);
        check_spawn_overlaps(&swarms, &f.world, &f.obstacles, &mut ck);
        let swarms = jitter_starts(swarms, f.noise.start, f.seed);
        if ck.problems.is_empty() {
            Ok(SwarmScene {
                name: f.name,
                description: f.description,
                world: WorldSpec { walls: Some(f.world.walls.unwrap_or(!paper)), ..f.world },
                time: f.time,
                seed: f.seed,
                controllers: base.0,
                swarms,
                obstacles: f.obstacles,
                controller: f.controller,
                profile: f.profile,
                actuation,
                routing: f.routing.or(paper.then_some(false)),
                noise,
                start_jitter: f.noise.start,
                sensing,
            })
        } else {
            ck.problems.sort_by_key(|p| (p.line.is_none(), p.line, p.column));
            Err(SceneError { file: file.to_path_buf(), problems: ck.problems })
        }
    }

    /// Total robots.
    pub fn robot_count(&self) -> usize {
        self.swarms.iter().map(|s| s.positions.len()).sum()
    }

    /// Physics steps in `time.duration`.
    pub fn steps(&self) -> u64 {
        (f64::from(self.time.duration) / f64::from(self.time.dt)).round() as u64
    }
}

/// The scene's `noise`: every field a finite number at least 0; the plugin's [`Noise`] with
/// the scene's seed.
fn check_noise(f: &SceneFile, ck: &mut Checker) -> crate::plugin::Noise {
    let n = f.noise;
    for (key, value) in [
        ("position", n.position),
        ("velocity", n.velocity),
        ("actuation", n.actuation),
        ("start", n.start),
    ] {
        if !(value.is_finite() && value >= 0.0) {
            let message = format!("must be a finite number at least 0, got {value}");
            ck.problem(None, key, format!("noise.{key}"), message);
        }
    }
    crate::plugin::Noise {
        position: n.position,
        velocity: n.velocity,
        actuation: n.actuation,
        seed: f.seed,
    }
}

/// The scene's `sensing`: each range a number at least 0 (`inf` as good as left out).
fn check_sensing(f: &SceneFile, ck: &mut Checker) -> crate::plugin::Sensing {
    let s = f.sensing;
    let mut range = |key: &str, value: Option<f32>| match value {
        None => f32::INFINITY,
        Some(v) if v >= 0.0 => v,
        Some(v) => {
            let message = format!("must be a number at least 0, got {v}");
            ck.problem(None, key, format!("sensing.{key}"), message);
            f32::INFINITY
        }
    };
    crate::plugin::Sensing {
        swarm_range: range("swarm_range", s.swarm_range),
        robot_range: range("robot_range", s.robot_range),
        obstacle_range: range("obstacle_range", s.obstacle_range),
    }
}

/// Moves every start position by up to `radius`, uniformly over the disc, from a stream of
/// `seed` of its own (the layouts' draws are not touched, so `radius` 0 changes nothing).
fn jitter_starts(mut swarms: Vec<SceneSwarm>, radius: f32, seed: u64) -> Vec<SceneSwarm> {
    if !(radius > 0.0 && radius.is_finite()) {
        return swarms;
    }
    let mut rng = SplitMix64::new(seed ^ 0x6a69_7474_6572);
    for p in swarms.iter_mut().flat_map(|s| s.positions.iter_mut()) {
        #[cfg(not(feature = "dim3"))]
        {
            let r = radius * rng.unit().sqrt();
            let angle = std::f32::consts::TAU * rng.unit();
            *p += Vect::from_angle(angle) * r;
        }
        // Uniform over the ball: a radius by volume, a direction uniform on the sphere.
        #[cfg(feature = "dim3")]
        {
            let r = radius * rng.unit().cbrt();
            let (z, angle) = (2.0 * rng.unit() - 1.0, std::f32::consts::TAU * rng.unit());
            let across = (1.0 - z * z).max(0.0).sqrt();
            *p += Vect::new(across * angle.cos(), across * angle.sin(), z) * r;
        }
    }
    swarms
}

/// The scene's own fields: the world, the time, the name, the robot limit, the controller.
fn check_header(f: &SceneFile, max_robots: usize, ck: &mut Checker) {
    for extent in Vect::from(f.world.size).to_array() {
        ck.positive(None, "world.size", "size", extent);
    }
    ck.positive(None, "time.dt", "dt", f.time.dt);
    ck.positive(None, "time.duration", "duration", f.time.duration);
    if !(f.time.settle.is_finite() && f.time.settle >= 0.0) {
        ck.problem(
            None,
            "settle",
            "time.settle".into(),
            format!("must be a finite number ≥ 0, got {}", f.time.settle),
        );
    }
    if f.time.substeps == 0 {
        ck.problem(None, "substeps", "time.substeps".into(), "must be at least 1".into());
    }
    if f.time.record_every == 0 {
        ck.problem(None, "record_every", "time.record_every".into(), "must be at least 1".into());
    }
    if f.name.trim().is_empty() {
        ck.problem(None, "name", "name".into(), "must not be empty".into());
    }
    if f.swarms.is_empty() {
        ck.problem(None, "swarms", "swarms".into(), "a scene needs at least one swarm".into());
    }
    let total: usize = f.swarms.iter().map(|s| s.robots).sum();
    if total > max_robots {
        ck.problem(
            None,
            "swarms",
            "swarms".into(),
            format!("{total} robots in all, more than the limit of {max_robots}"),
        );
    }

    if matches!(f.controller, Steering::Orca(_)) && !cfg!(feature = "orca") {
        ck.problem(
            None,
            "controller",
            "controller".into(),
            "ORCA needs bevy_fuzzy_swarm's `orca` feature (the command line has it)".into(),
        );
    }
}

/// One swarm of the file (the `i`th, `s`) with the scene's defaults (`base`: its controllers
/// and arrival radius, and its robot) applied, its fields checked and its robots laid out.
fn resolve_swarm(
    i: usize,
    s: &super::SwarmFile,
    f: &SceneFile,
    (base, base_robot): (&(SwarmControllers, f32), Robot),
    max_robots: usize,
    rng: &mut SplitMix64,
    ck: &mut Checker,
) -> SceneSwarm {
    let size = Vect::from(f.world.size);
    let anchor = Some(s.name.as_str());
    let prefix = format!("swarms[{i}].");
    if s.name.trim().is_empty() {
        ck.problem(None, "name", format!("{prefix}name"), "must not be empty".into());
    } else if f.swarms[..i].iter().any(|o| o.name == s.name) {
        ck.problem(
            anchor,
            "name",
            format!("{prefix}name"),
            format!("the name \"{}\" is used by another swarm", s.name),
        );
    }
    if s.robots == 0 {
        ck.problem(
            anchor,
            "robots",
            format!("{prefix}robots"),
            "a swarm needs at least one robot".into(),
        );
    }
    let robot = merge_robot(base_robot, &s.robot);
    // The paper profile's robots have no top speed unless the scene gives one.
    let unbounded = f.robot.max_speed.is_none() && s.robot.max_speed.is_none();
    for (key, value) in [
        ("radius", robot.radius),
        ("mass", robot.mass),
        ("max_speed", robot.max_speed),
        ("max_force", robot.max_force),
        ("response_time", robot.response_time),
    ] {
        if key == "max_speed" && unbounded && value == f32::INFINITY {
            continue;
        }
        let overridden = s.robot_field(key);
        let path = if overridden { format!("{prefix}robot.{key}") } else { format!("robot.{key}") };
        ck.positive(if overridden { anchor } else { None }, &path, key, value);
    }
    let (mut controllers, arrival_radius) =
        merge_controllers(base, &s.controllers, anchor, &prefix, ck);
    if f.controllers.internal.desired_distance.is_none()
        && s.controllers.internal.desired_distance.is_none()
    {
        controllers.internal.desired_distance = crate::defaults::desired_distance(robot.radius);
    }
    let mut inside = |point: Vect, key: &str, path: String| {
        ck.finite(anchor, &path, key, &point.to_array());
        if point.is_finite() && !(point.cmpge(Vect::ZERO).all() && point.cmple(size).all()) {
            let message = format!("{} is outside the world {}", show(point), show_extent(size));
            ck.problem(anchor, key, path, message);
        }
        point
    };
    let goal = inside(Vect::from(s.goal), "goal", format!("{prefix}goal"));
    let waypoints: Vec<Vect> = s
        .waypoints
        .iter()
        .enumerate()
        .map(|(k, &p)| inside(Vect::from(p), "waypoints", format!("{prefix}waypoints[{k}]")))
        .collect();
    if let Some(formation) = &s.formation {
        let path = format!("{prefix}formation");
        let problem = match formation {
            Formation::Line { angle } if !angle.is_finite() => {
                Some(format!("the angle must be a finite number, got {angle}"))
            }
            Formation::Wedge { angle } if !(*angle > 0.0 && *angle <= 180.0) => {
                Some(format!("the opening angle must be in (0, 180] degrees, got {angle}"))
            }
            Formation::Points(points) if points.len() != s.robots => Some(format!(
                "{} points for {} robots: give one point a robot",
                points.len(),
                s.robots
            )),
            Formation::Points(points) if points.iter().any(|&p| !Vect::from(p).is_finite()) => {
                Some("every point must be finite".into())
            }
            Formation::Points(points)
                if (0..points.len()).any(|i| points[..i].contains(&points[i])) =>
            {
                Some("two points coincide".into())
            }
            _ => None,
        };
        if let Some(message) = problem {
            ck.problem(anchor, "formation", path, message);
        }
    }
    let color = match &s.color {
        None => SwarmColor::nth(i).0,
        Some(text) => parse_color(text).unwrap_or_else(|| {
            ck.problem(
                anchor,
                "color",
                format!("{prefix}color"),
                format!("\"{text}\" is not a colour of the form \"#rrggbb\""),
            );
            [0, 0, 0]
        }),
    };
    #[cfg(feature = "dim3")]
    let spawn_ok = super::space::check_spawn(&s.spawn, anchor, &prefix, ck);
    #[cfg(not(feature = "dim3"))]
    let mut centred = |center: (f32, f32), key: &str, size: f32| {
        ck.finite(anchor, &format!("{prefix}spawn.center"), "center", &[center.0, center.1]);
        ck.positive(anchor, &format!("{prefix}spawn.{key}"), key, size);
        size.is_finite() && size > 0.0
    };
    #[cfg(not(feature = "dim3"))]
    let spawn_ok = match &s.spawn {
        &super::Spawn::Grid { center, spacing } => centred(center, "spacing", spacing),
        &super::Spawn::Disc { center, radius } | &super::Spawn::Random { center, radius } => {
            centred(center, "radius", radius)
        }
        super::Spawn::Points(points) => {
            let flat: Vec<f32> = points.iter().flat_map(|p| [p.0, p.1]).collect();
            ck.finite(anchor, &format!("{prefix}spawn"), "spawn", &flat);
            flat.iter().all(|v| v.is_finite())
        }
    };
    let positions = if spawn_ok && s.robots > 0 && s.robots <= max_robots && robot.radius > 0.0 {
        #[cfg(not(feature = "dim3"))]
        let positions = layout::positions(&s.spawn, s.robots, robot.radius, rng);
        #[cfg(feature = "dim3")]
        let positions = super::space::positions(&s.spawn, s.robots, robot.radius, rng);
        match positions {
            Ok(p) => p,
            Err(message) => {
                ck.problem(anchor, "spawn", format!("{prefix}spawn"), message);
                Vec::new()
            }
        }
    } else {
        Vec::new()
    };
    SceneSwarm {
        name: s.name.clone(),
        color,
        goal,
        waypoints,
        formation: s.formation.clone(),
        arrival_radius,
        robot,
        controllers,
        spawn: s.spawn.clone(),
        positions,
    }
}

/// Every obstacle finite, of a positive size, a polygon convex, a patrol well formed.
#[cfg(not(feature = "dim3"))]
fn check_obstacles(obstacles: &[ObstacleSpec], ck: &mut Checker) {
    let mut patrols = 0;
    for (i, o) in obstacles.iter().enumerate() {
        let path = format!("obstacles[{i}]");
        match o {
            ObstacleSpec::Circle { center, radius, .. } => {
                ck.finite(None, &path, "obstacles", &[center.0, center.1]);
                ck.positive(None, &format!("{path}.radius"), "obstacles", *radius);
            }
            ObstacleSpec::Rect { center, size, angle, .. } => {
                ck.finite(None, &path, "obstacles", &[center.0, center.1, *angle]);
                ck.positive(None, &format!("{path}.size"), "obstacles", size.0);
                ck.positive(None, &format!("{path}.size"), "obstacles", size.1);
            }
            ObstacleSpec::Polygon(points, _) => {
                let flat: Vec<f32> = points.iter().flat_map(|p| [p.0, p.1]).collect();
                ck.finite(None, &path, "obstacles", &flat);
                if points.len() < 3 || !convex(points) {
                    ck.problem(
                        None,
                        "obstacles",
                        path.clone(),
                        "a polygon needs at least 3 points in convex order".into(),
                    );
                }
            }
        }
        if let Motion::Patrol { points, speed } = o.motion() {
            check_patrol(points, *speed, &format!("{path}.motion"), patrols, ck);
            patrols += 1;
        }
    }
}

/// A patrol's points finite and at least one, its speed positive; `nth` is its place among
/// the file's patrols, to find its line.
pub(crate) fn check_patrol(
    points: &[Coords],
    speed: f32,
    path: &str,
    nth: usize,
    ck: &mut Checker,
) {
    let start = ck.text.match_indices("Patrol(").nth(nth).map(|(i, _)| i);
    let flat: Vec<f32> = points.iter().flat_map(|&p| Vect::from(p).to_array()).collect();
    if let Some(v) = flat.iter().find(|v| !v.is_finite()) {
        let message = format!("must be finite numbers, got {v}");
        ck.problem_after(start, "points", format!("{path}.points"), message);
    }
    if points.is_empty() {
        let message = "a patrol needs at least one point to go to".into();
        ck.problem_after(start, "points", format!("{path}.points"), message);
    }
    if !(speed.is_finite() && speed > 0.0) {
        let message = format!("must be a finite number greater than 0, got {speed}");
        ck.problem_after(start, "speed", format!("{path}.speed"), message);
    }
}

/// No goal or waypoint inside an obstacle.
fn check_goals_clear_of_obstacles(
    swarms: &[SceneSwarm],
    obstacles: &[ObstacleSpec],
    ck: &mut Checker,
) {
    for (i, swarm) in swarms.iter().enumerate() {
        let points = std::iter::once(("goal", format!("swarms[{i}].goal"), swarm.goal)).chain(
            swarm
                .waypoints
                .iter()
                .enumerate()
                .map(|(k, &p)| ("waypoints", format!("swarms[{i}].waypoints[{k}]"), p)),
        );
        for (key, path, p) in points {
            if obstacles.iter().any(|o| obstacle_gap(o, p) < 0.0) {
                let message = format!("{} is inside an obstacle", show(p));
                ck.problem(Some(&swarm.name), key, path, message);
            }
        }
    }
}

impl super::SwarmFile {
    fn robot_field(&self, key: &str) -> bool {
        let r = &self.robot;
        match key {
            "radius" => r.radius.is_some(),
            "mass" => r.mass.is_some(),
            "max_speed" => r.max_speed.is_some(),
            "max_force" => r.max_force.is_some(),
            _ => r.response_time.is_some(),
        }
    }
}

/// Robots that start overlapping each other, a wall, or an obstacle, or outside the world.
fn check_spawn_overlaps(
    swarms: &[SceneSwarm],
    world: &WorldSpec,
    obstacles: &[ObstacleSpec],
    ck: &mut Checker,
) {
    let size = Vect::from(world.size);
    // Sort by x and sweep: only robots within two radii in x can overlap.
    let mut all: Vec<(usize, usize, Vect, f32)> = swarms
        .iter()
        .enumerate()
        .flat_map(|(s, sw)| {
            sw.positions.iter().enumerate().map(move |(k, &p)| (s, k, p, sw.robot.radius))
        })
        .collect();
    let max_r = all.iter().map(|e| e.3).fold(0.0f32, f32::max);
    all.sort_by(|a, b| a.2.x.total_cmp(&b.2.x));
    let mut reported = 0;
    for i in 0..all.len() {
        let (s, k, p, r) = all[i];
        let name = swarms[s].name.as_str();
        if (p - r).cmplt(Vect::ZERO).any() || (p + r).cmpgt(size).any() {
            let what = if world.has_walls() {
                "overlaps a wall or lies outside the world"
            } else {
                "lies outside the world"
            };
            ck.problem(
                Some(name),
                "spawn",
                format!("swarms[{s}].spawn"),
                format!("robot {k} at {} {what} {}", show_1(p), show_extent(size)),
            );
            reported += 1;
        }
        for obstacle in obstacles {
            if obstacle_gap(obstacle, p) < r {
                ck.problem(
                    Some(name),
                    "spawn",
                    format!("swarms[{s}].spawn"),
                    format!("robot {k} at {} overlaps an obstacle", show_1(p)),
                );
                reported += 1;
            }
        }
        for &(s2, k2, q, r2) in all[i + 1..].iter().take_while(|e| e.2.x - p.x < r + max_r) {
            if p.distance(q) < r + r2 {
                ck.problem(
                    Some(name),
                    "spawn",
                    format!("swarms[{s}].spawn"),
                    format!(
                        "robot {k} of \"{name}\" at {} overlaps robot {k2} of \"{}\" at {}",
                        show_1(p),
                        swarms[s2].name,
                        show_1(q)
                    ),
                );
                reported += 1;
            }
        }
        if reported >= 20 {
            ck.problem(
                None,
                "swarms",
                "swarms".into(),
                "more overlapping robots not listed".into(),
            );
            break;
        }
    }
}

/// Distance from `p` to an obstacle's boundary (negative inside).
#[cfg(feature = "dim3")]
pub(crate) fn obstacle_gap(obstacle: &ObstacleSpec, p: Vect) -> f32 {
    obstacle.gap(p)
}

/// Distance from `p` to an obstacle's boundary (negative inside).
#[cfg(not(feature = "dim3"))]
pub(crate) fn obstacle_gap(obstacle: &ObstacleSpec, p: Vect) -> f32 {
    match obstacle {
        &ObstacleSpec::Circle { center, radius, .. } => p.distance(Vect::from(center)) - radius,
        &ObstacleSpec::Rect { center, size, angle, .. } => {
            if !angle.is_finite() {
                // Reported as the obstacle's own problem; no gap to judge others by.
                return f32::NAN;
            }
            let local = Vect::from_angle(-angle.to_radians()).rotate(p - Vect::from(center));
            let q = local.abs() - Vect::from(size) / 2.0;
            q.max(Vect::ZERO).length() + q.x.max(q.y).min(0.0)
        }
        ObstacleSpec::Polygon(points, _) => {
            // Signed distance to a convex polygon: the largest signed edge distance, or the
            // distance to the boundary outside.
            let n = points.len();
            if n < 3 {
                return f32::INFINITY;
            }
            let area: f32 = (0..n)
                .map(|i| points[i].0 * points[(i + 1) % n].1 - points[(i + 1) % n].0 * points[i].1)
                .sum();
            let orient = area.signum();
            let mut inside = true;
            let mut best = f32::INFINITY;
            let mut max_edge = f32::NEG_INFINITY;
            for i in 0..n {
                let a = Vect::from(points[i]);
                let b = Vect::from(points[(i + 1) % n]);
                let e = b - a;
                let normal = Vect::new(e.y, -e.x).normalize_or_zero() * orient;
                let d = (p - a).dot(normal);
                max_edge = max_edge.max(d);
                if d > 0.0 {
                    inside = false;
                }
                let t =
                    ((p - a).dot(e) / e.length_squared().max(f32::MIN_POSITIVE)).clamp(0.0, 1.0);
                best = best.min(p.distance(a + e * t));
            }
            if inside { max_edge } else { best }
        }
    }
}

#[cfg(all(test, not(feature = "dim3")))]
mod tests {
    use super::SwarmScene;

    const ORCA: &str = "(name: \"o\",\n controller: Orca(time_horizon: 3.0),\n swarms: [(name: \"a\", robots: 1, spawn: Points([(100.0, 100.0)]), goal: (900.0, 900.0))])";

    #[cfg(not(feature = "orca"))]
    #[test]
    fn orca_is_refused_without_the_feature() {
        let message = SwarmScene::parse(ORCA, "o.ron").unwrap_err().to_string();
        for words in ["o.ron", "controller", "`orca` feature", "line 2"] {
            assert!(message.contains(words), "{message}");
        }
    }

    #[cfg(feature = "orca")]
    #[test]
    fn orca_is_read_with_the_feature() {
        let scene = SwarmScene::parse(ORCA, "o.ron").unwrap();
        assert!(matches!(scene.controller, crate::plugin::Steering::Orca(_)));
    }
}
