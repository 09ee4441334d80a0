//! Scene files as Bevy assets (feature `asset`): a loader with the command line's validation
//! and messages, and [`SwarmSceneRoot`], an entity that spawns a scene's walls, obstacles and
//! swarms as its [`SceneParts`], despawns them with itself, and spawns them anew when the
//! asset changes (a hot reload with Bevy's `file_watcher`, or an edit through
//! `Assets<SwarmScene>`).
//!
//! ```no_run
//! use bevy::prelude::*;
//! use bevy_fuzzy_swarm::prelude::*;
//!
//! fn setup(mut commands: Commands, assets: Res<AssetServer>) {
//!     // Its swarms, walls and obstacles, 500 units to the right of the file's coordinates.
//!     let scene = assets.load::<SwarmScene>("scenes/three_swarms.ron");
//!     commands.spawn(SwarmSceneRoot::new(scene).with_offset(Vec2::new(500.0, 0.0)));
//! }
//! ```

use crate::dim::Vect;
use bevy::asset::io::Reader;
use bevy::asset::{AssetLoader, LoadContext};
use bevy::prelude::*;

use super::spawn::{static_parts, swarm_specs};
use super::{SceneError, SceneOptions, SwarmScene};
use crate::plugin::{Obstacle, SpawnSwarm, Wall};

/// Adds the [`SwarmScene`] asset, its loader and [`SwarmSceneRoot`]'s spawning. Needs Bevy's
/// `AssetPlugin` (part of `DefaultPlugins`) and, to run what it spawns, `SwarmPlugins`
/// and Rapier.
#[derive(Debug, Default, Clone, Copy)]
pub struct SwarmScenePlugin;

impl Plugin for SwarmScenePlugin {
    fn build(&self, app: &mut App) {
        app.init_asset::<SwarmScene>()
            .register_asset_loader(SwarmSceneLoader)
            .register_type::<SwarmSceneRoot>()
            .register_type::<PartOfScene>()
            .register_type::<SceneParts>()
            .add_systems(PreUpdate, spawn_scene_roots);
    }
}

/// Loads `.swarm.ron` files (and any file loaded as a `SwarmScene`, as `scenes/*.ron` are)
/// with the validation of [`SwarmScene::load`]: a bad file fails to load with the same
/// message the command line prints (file, line, field).
#[derive(Debug, Default, Clone, Copy, TypePath)]
pub struct SwarmSceneLoader;

impl AssetLoader for SwarmSceneLoader {
    type Asset = SwarmScene;
    type Settings = ();
    type Error = SceneError;

    async fn load(
        &self,
        reader: &mut dyn Reader,
        _settings: &(),
        load_context: &mut LoadContext<'_>,
    ) -> Result<SwarmScene, SceneError> {
        let path = load_context.path().path().to_path_buf();
        let mut bytes = Vec::new();
        reader
            .read_to_end(&mut bytes)
            .await
            .map_err(|e| SceneError::whole_file(&path, format!("cannot read the file: {e}")))?;
        // The controller files it names (`Fis`, `Fll`), through the asset server, relative to
        // the scene.
        let text = String::from_utf8_lossy(&bytes).into_owned();
        let dir = path.parent().unwrap_or(std::path::Path::new("")).to_path_buf();
        let mut files = std::collections::HashMap::new();
        for file in SwarmScene::controller_files(&text) {
            let at = dir.join(&file);
            let read = load_context.read_asset_bytes(at.clone()).await;
            files.insert(
                file,
                read.map(|b| String::from_utf8_lossy(&b).into_owned())
                    .map_err(|e| format!("{}: {e}", at.display())),
            );
        }
        let read = |file: &std::path::Path| -> Result<String, String> {
            files.get(file).cloned().unwrap_or_else(|| Err(format!("{}: not read", file.display())))
        };
        let text = super::resolve::scene_text(bytes, &path)?;
        SwarmScene::parse_with(
            &text,
            &path,
            &SceneOptions { read: Some(&read), ..SceneOptions::default() },
        )
    }

    fn extensions(&self) -> &[&str] {
        &["swarm.ron"]
    }
}

/// An entity that spawns a scene asset: its walls, obstacles and swarms (shifted by
/// `offset`) become its [`SceneParts`] once the asset is loaded, despawn with it, and are
/// spawned anew whenever the asset changes or the root's handle or offset does.
///
/// The scene's `controller` is not applied (it is the app's [`Steering`] resource,
/// shared by every scene in the app), and neither are its `time` settings (the app's
/// schedule and Rapier's timestep are the game's).
///
/// [`Steering`]: crate::plugin::Steering
#[derive(Component, Reflect, Debug, Clone, Default, PartialEq)]
#[reflect(Component, Default)]
pub struct SwarmSceneRoot {
    /// The scene.
    pub scene: Handle<SwarmScene>,
    /// Added to every position of the scene (starts, goals, waypoints, obstacles, walls).
    pub offset: Vect,
}

impl SwarmSceneRoot {
    /// A root for `scene`, in the file's coordinates.
    pub fn new(scene: Handle<SwarmScene>) -> Self {
        Self { scene, offset: Vect::ZERO }
    }

    /// Shifts the whole scene by `offset`.
    pub fn with_offset(mut self, offset: Vect) -> Self {
        self.offset = offset;
        self
    }
}

/// A wall, obstacle or swarm spawned by a [`SwarmSceneRoot`] (a relationship: despawning the
/// root despawns it, and a swarm's robots go with their swarm).
#[derive(Component, Reflect, Debug, Clone, Copy, PartialEq, Eq)]
#[reflect(Component)]
#[relationship(relationship_target = SceneParts)]
pub struct PartOfScene(pub Entity);

/// What a [`SwarmSceneRoot`] spawned: its swarms, walls and obstacles.
#[derive(Component, Reflect, Debug, Default)]
#[reflect(Component)]
#[relationship_target(relationship = PartOfScene, linked_spawn)]
pub struct SceneParts(Vec<Entity>);

impl SceneParts {
    /// The parts, in the order they were spawned: walls, obstacles, then swarms in file order.
    pub fn entities(&self) -> &[Entity] {
        &self.0
    }
}

/// What a root last spawned: from which asset, at which offset.
#[derive(Component, Debug, Clone, Copy, PartialEq)]
struct SpawnedScene {
    scene: AssetId<SwarmScene>,
    offset: Vect,
}

/// Spawns every root whose scene is loaded and not yet spawned as it says, and respawns
/// those whose scene asset changed.
fn spawn_scene_roots(
    mut commands: Commands,
    mut events: MessageReader<AssetEvent<SwarmScene>>,
    scenes: Res<Assets<SwarmScene>>,
    roots: Query<(Entity, &SwarmSceneRoot, Option<&SpawnedScene>, Option<&SceneParts>)>,
) {
    let changed: Vec<AssetId<SwarmScene>> = events
        .read()
        .filter_map(|e| match e {
            AssetEvent::Modified { id } => Some(*id),
            _ => None,
        })
        .collect();
    for (root, spec, spawned, parts) in &roots {
        let id = spec.scene.id();
        let current = SpawnedScene { scene: id, offset: spec.offset };
        if spawned == Some(&current) && !changed.contains(&id) {
            continue;
        }
        let Some(scene) = scenes.get(id) else { continue };
        for &part in parts.map_or(&[][..], SceneParts::entities) {
            commands.entity(part).despawn();
        }
        for part in static_parts(scene, spec.offset) {
            let wall = part.wall;
            let (body, patrol) = part.body();
            let mut e = commands.spawn((body, PartOfScene(root)));
            if let Some(patrol) = patrol {
                e.insert(patrol);
            }
            if wall {
                e.insert(Wall)
            } else {
                e.insert(Obstacle)
            };
        }
        for (swarm_spec, color) in swarm_specs(scene, spec.offset) {
            let swarm = commands.spawn_swarm(swarm_spec);
            commands.entity(swarm).insert((color, PartOfScene(root)));
        }
        commands.entity(root).insert(current);
    }
}
