#!/usr/bin/env bash
# Long run: 1,000 robots, 100,000 steps; prints resident memory along the way.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo test --release --test robustness -- --ignored soak --nocapture
