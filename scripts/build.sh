#!/usr/bin/env bash
# Configures and builds one CMake preset (default: "default") from the repository root.
#   scripts/build.sh [preset]
set -euo pipefail
cd "$(dirname "$0")/.."
preset="${1:-default}"
cmake --preset "$preset" >/dev/null
cmake --build --preset "$preset"
