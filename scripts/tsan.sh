#!/usr/bin/env bash
# ThreadSanitizer run of the threaded parts of pamctl (the `tsan` preset, build/tsan):
#   - neural-network training with 2 worker threads (NnTrain.*, Golden.OneEpochOfTrain*),
#   - the in-process transport and the rig/control nodes with their log writer thread,
#   - Fast DDS participants in separate processes (FastDdsTransport.*, NodesOverFastDds.*: the
#     `pamctl node` tool and the peers are TSan builds too, and a report makes them exit 66),
#   - the closed loop across processes (rig node + control node over DDS, TrackingMatches...).
# The rest of the suite is single-threaded (the in-process ClosedLoop and the MPC included: no
# threads, the MPC deadline is a wall-clock check inside Ipopt's callback) and runs under
# ASan+UBSan (scripts/test.sh asan). Keeping to these tests keeps the TSan stage of .ci/run
# short (build of the core, estimators, transport and tool, then about 2 minutes of tests).
# Suppressions (third-party internals only, each with its reason): tests/tsan.supp.
#
# Usage: scripts/tsan.sh [extra ctest arguments]
set -euo pipefail
cd "$(dirname "$0")/.."

targets=(pamctl_tool transport_peer test_nn test_transport_core test_nodes test_transport_fastdds
         test_nodes_fastdds test_tracking_fastdds)
tests='^(NnTrain\.|Torch/Golden\.OneEpochOfTrain|InProcessTransport\.|RigNode\.|ControlNode\.|FastDdsTransport\.|NodesOverFastDds\.)'

mkdir -p build && cmake --preset tsan >build/tsan.configure.log 2>&1 || { cat build/tsan.configure.log; exit 1; }
# Targets that this configuration lacks (no Fast DDS) are skipped, not an error.
available=()
for t in "${targets[@]}"; do
  if ninja -C build/tsan -t targets all | grep -q "^$t:"; then available+=("$t"); fi
done
cmake --build --preset tsan --target "${available[@]}"
ctest --preset tsan -R "$tests" "$@"
