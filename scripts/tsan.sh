#!/usr/bin/env bash
# ThreadSanitizer run of the threaded parts of pamctl (the `tsan` preset, build/tsan):
#   - neural-network training with 2 worker threads (NnTrain.*, Golden.OneEpochOfTrain*),
#   - the in-process transport and the rig/control nodes with their log writer thread (also
#     with faulty sensor values, ControlNodeFaults.*),
#   - Fast DDS participants in separate processes (FastDdsTransport.*, NodesOverFastDds.*: the
#     `pamctl node` tool and the peers are TSan builds too, and a report makes them exit 66),
#   - the closed loop across processes: rig node + control node (PID) over DDS, stopped by
#     SIGINT/SIGTERM at many moments (Signals.Nodes*). NodesOverFastDds.TrackingMatches* and
#     TrackOverFastDds.* run the same loop but assert tracking accuracy within 10 % of the
#     in-process loop, which TSan's slowdown (5-15x, on a loaded machine) breaks by timing
#     alone: they are left out here and run in the default and ASan builds,
#   - RemotePlant (a rig node in its own thread behind the plant `track --rig dds:` drives),
#   - FastDdsTransport.SeveralRigsOnOneParticipant* is left out: its peer is a second
#     participant in the test process, matched with the first, and under TSan's slowdown
#     Fast DDS 2.9 deadlocks tearing them down (the main thread deleting a DataReader waits on
#     the event thread, which waits in WLPListener::onNewCacheChangeAdded for a lock of the
#     intra-process delivery; gdb, 2026-12-22). pamctl's nodes host several rigs on one
#     participant, never two matched participants in a process; the default and ASan builds run
#     the test,
#   - `pamctl node echo` against node processes (NodeInspect.*). NodeInspect.List* is left out:
#     under TSan's slowdown `node list --listen-s 2` ends before discovery has found the nodes
#     (3 of 3 runs found none; no report). CycloneInterop.* is left out too: its Cyclone DDS
#     peer, built with -fsanitize=thread against Debian's uninstrumented libddsc, reports
#     libddsc's reuse of its own receive buffers (recvmsg vs memcpy, both inside libddsc) as a
#     race and exits 66; the pamctl nodes of those tests are the ones NodesOverFastDds runs.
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
         test_nodes_fastdds test_node_faults test_signals test_remote_plant test_node_inspect)
tests='^(NnTrain\.|Torch/Golden\.OneEpochOfTrain|InProcessTransport\.|RigNode\.|ControlNode\.|FastDdsTransport\.|NodesOverFastDds\.|ControlNodeFaults\.|Signals\.Nodes|RemotePlant\.|NodeInspect\.)'
skip='TrackingMatchesTheInProcessClosedLoop|NodeInspect\.List|SeveralRigsOnOneParticipant'

mkdir -p build && cmake --preset tsan >build/tsan.configure.log 2>&1 || { cat build/tsan.configure.log; exit 1; }
# Targets that this configuration lacks (no Fast DDS) are skipped, not an error.
# The target list is read once: `ninja ... | grep -q` under pipefail fails at random (grep -q
# exits at the first match, ninja then dies of SIGPIPE), which silently dropped targets.
all_targets="$(ninja -C build/tsan -t targets all)"
available=()
for t in "${targets[@]}"; do
  if grep -q "^$t:" <<<"$all_targets"; then available+=("$t"); fi
done
missing=()
for t in "${targets[@]}"; do [[ " ${available[*]} " == *" $t "* ]] || missing+=("$t"); done
echo "tsan: building ${available[*]}"
[[ ${#missing[@]} -eq 0 ]] || echo "tsan: not in this configuration (skipped): ${missing[*]}"
cmake --build --preset tsan --target "${available[@]}"
ctest --preset tsan -R "$tests" -E "$skip" "$@"
