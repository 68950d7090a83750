#!/usr/bin/env bash
# The main job: build pamctl, then simulate the paper's data sets and summarise them.
# Everything it writes goes to out/ (or $PAMCTL_OUT).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh default
PAMCTL=build/default/bin/pamctl
OUT="${PAMCTL_OUT:-out}"
mkdir -p "$OUT"
"$PAMCTL" --version
