#!/usr/bin/env bash
# Builds a preset (default: "default") and runs its whole test suite with ctest.
#   scripts/test.sh [preset]
set -euo pipefail
cd "$(dirname "$0")/.."
preset="${1:-default}"
bash scripts/build.sh "$preset"
ctest --preset "$preset"
