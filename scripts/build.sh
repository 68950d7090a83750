#!/usr/bin/env bash
# Configures and builds one CMake preset (default: "default") from the repository root,
# optionally only some targets (the demo builds just the tool and the Python module).
#   scripts/build.sh [preset [target...]]
set -euo pipefail
cd "$(dirname "$0")/.."
preset="${1:-default}"
shift || true
cmake --preset "$preset" >/dev/null
if [ "$#" -gt 0 ]; then
  cmake --build --preset "$preset" --target "$@"
else
  cmake --build --preset "$preset"
fi
