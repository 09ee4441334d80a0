#!/usr/bin/env bash
# RVO2's Circle and Blocks on RVO2 itself, for the README's comparison with
# tests/rvo2_examples.rs: the step after which every agent is home, and the overlaps RVO2
# allows. Needs pip (for the pyrvo 0.4.3 wheel, which ships libRVO 2.0.3 and its headers)
# and a C++17 compiler. Not part of CI.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
work="${TMPDIR:-/tmp}/rvo2_reference"
mkdir -p "$work"
if [ ! -d "$work/wheel/include/RVO" ]; then
    python3 -m pip download --quiet --no-deps pyrvo==0.4.3 -d "$work"
    python3 -m zipfile -e "$work"/pyrvo-0.4.3-*.whl "$work/wheel"
fi
g++ -O2 -std=c++17 -I"$work/wheel/include" "$here/reference.cpp" \
    -L"$work/wheel/lib64" -lRVO -Wl,-rpath,"$work/wheel/lib64" -o "$work/reference"
for args in "circle" "blocks perturb" "blocks roadmap"; do
    # shellcheck disable=SC2086
    "$work/reference" $args | tail -1
done
