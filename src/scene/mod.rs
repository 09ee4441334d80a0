//! Scene files (the README's "Scene files"): the RON format, its validation, and spawning a scene into a
//! Bevy [`World`](bevy::prelude::World) through the plugin.
//!
//! # Example
//!
//! ```
//! use bevy_fuzzy_swarm::scene::SwarmScene;
//!
//! let scene = SwarmScene::parse(
//!     r#"(name: "pair", swarms: [
//!         (name: "a", robots: 4, spawn: Grid(center: (200.0, 600.0), spacing: 40.0), goal: (1000.0, 600.0)),
//!         (name: "b", robots: 4, spawn: Disc(center: (1000.0, 600.0), radius: 30.0), goal: (200.0, 600.0)),
//!     ])"#,
//!     "pair.ron",
//! )
//! .unwrap();
//! assert_eq!(scene.swarms[1].positions.len(), 4);
//! assert_eq!(scene.time.dt, 0.02); // defaulted
//! ```

#[cfg(feature = "asset")]
mod asset;
mod error;
mod format;
#[cfg(not(feature = "dim3"))]
mod layout;
mod live;
mod resolve;
mod resolved;
#[cfg(feature = "dim3")]
mod space;
mod spawn;

#[cfg(feature = "asset")]
pub use asset::{PartOfScene, SceneParts, SwarmSceneLoader, SwarmScenePlugin, SwarmSceneRoot};
pub use error::{Problem, SceneError};
pub use format::{
    ActuationSpec, AvoidanceSpec, ControllersSpec, GoalSpec, InternalSpec, Motion, NoiseSpec,
    PairSpec, Profile, RobotSpec, SceneFile, SensingSpec, SwarmFile, TimeSpec, WorldSpec,
};
#[cfg(not(feature = "dim3"))]
pub use format::{ObstacleSpec, Spawn};
pub use live::{LivePlayback, LiveScene, RestartScene, SwarmLiveScenePlugin, step_once};
pub use resolve::{DEFAULT_MAX_ROBOTS, EditScene, ReadFile, SceneOptions, SceneSwarm, SwarmScene};
#[cfg(feature = "dim3")]
pub use space::{ObstacleSpec, Spawn};

/// The old name of [`SwarmScene`] (it clashed with Bevy's `Scene` in glob imports).
#[deprecated(since = "0.1.0", note = "renamed to `SwarmScene`")]
pub type Scene = SwarmScene;
pub use spawn::spawn_scene;

/// `n` points at least `min` apart: each a draw of `draw` (`None`: a draw thrown away),
/// kept where it keeps `min` from every point kept before it; `None` after 2,000 draws a
/// point (the `Random` layouts of both dimensions).
pub(crate) fn place_apart(
    n: usize,
    min: f32,
    mut draw: impl FnMut() -> Option<crate::dim::Vect>,
) -> Option<Vec<crate::dim::Vect>> {
    let mut placed: Vec<crate::dim::Vect> = Vec::with_capacity(n);
    let mut tries = 0usize;
    while placed.len() < n {
        tries += 1;
        if tries > 2_000 * n.max(1) {
            return None;
        }
        let Some(p) = draw() else { continue };
        if placed.iter().all(|q| q.distance(p) >= min) {
            placed.push(p);
        }
    }
    Some(placed)
}

/// A deterministic 64-bit generator (SplitMix64) for seeded spawns.
#[derive(Debug, Clone)]
pub(crate) struct SplitMix64(u64);

impl SplitMix64 {
    pub(crate) fn new(seed: u64) -> Self {
        Self(seed)
    }

    pub(crate) fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[0, 1)`.
    pub(crate) fn unit(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }
}
