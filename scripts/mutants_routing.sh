#!/usr/bin/env bash
# Mutation run over src/model/routing.rs alone, against its own unit tests (docs/mutation-testing.md):
# the file needs only `bevy::math::Vec2` and `pathfinding`, so it is built in a scratch crate
# with a stand-in `bevy` that re-exports glam's `Vec2`, and each mutant takes seconds.
# Needs cargo-mutants (`cargo install cargo-mutants --locked`). Usage: scripts/mutants_routing.sh [cargo-mutants args]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
glam=$(grep -A1 '^name = "glam"' "$root/Cargo.lock" | grep -o '"0\.32\.[0-9]*"' | head -1 | tr -d '"')
pathfinding=$(grep -A1 '^name = "pathfinding"' "$root/Cargo.lock" | grep -o '"[0-9.]*"' | tr -d '"')
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
mkdir -p "$scratch/src" "$scratch/fake_bevy/src"
cat > "$scratch/fake_bevy/Cargo.toml" <<TOML
[package]
name = "bevy"
version = "0.0.0"
edition = "2024"

[dependencies]
glam = "=$glam"
TOML
echo 'pub mod math { pub use glam::Vec2; }' > "$scratch/fake_bevy/src/lib.rs"
cat > "$scratch/Cargo.toml" <<TOML
[package]
name = "routing_alone"
version = "0.0.0"
edition = "2024"

[dependencies]
bevy = { path = "fake_bevy" }
pathfinding = "=$pathfinding"
TOML
echo 'pub mod routing;' > "$scratch/src/lib.rs"
cp "$root/src/model/routing.rs" "$scratch/src/model/routing.rs"
cd "$scratch"
cargo test --quiet
cargo mutants --no-shuffle --timeout 30 --file src/model/routing.rs --output "$root/runs" "$@"
