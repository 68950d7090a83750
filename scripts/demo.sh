#!/usr/bin/env bash
# The main job: build pamctl, simulate the paper's data sets on the rig simulator, train the
# three estimators (fast preset), print the analogs of the paper's Tables 2 and 3 and of the
# manual-regulator run, close the loop on the estimates (PID and MPC), and write every figure
# and out/report.md. Everything goes to out/ (or $PAMCTL_OUT).
set -euo pipefail
cd "$(dirname "$0")/.."
# only what the demo runs: the tool and, when pybind11 is there, the Python module (the tests
# and examples are built by scripts/test.sh)
targets=(pamctl)
cmake --preset default >/dev/null
# (the list is read whole first: `... | grep -q` under pipefail fails when grep quits early)
build_targets="$(cmake --build --preset default --target help)"
if grep -q pamctl_python <<<"$build_targets"; then
  targets+=(pamctl_python)
fi
bash scripts/build.sh default "${targets[@]}"
PAMCTL="$PWD/build/default/bin/pamctl"
OUT="${PAMCTL_OUT:-out}"
mkdir -p "$OUT"
start=$(date +%s)
say() { printf '\n=== [%4ss] %s\n' "$(( $(date +%s) - start ))" "$*"; }

say "simulating the paper's sets (train: 4 loads, test: 3 new loads, manual regulator)"
"$PAMCTL" simulate --protocol train --seed 1 --out "$OUT/sim_train.csv"
"$PAMCTL" simulate --protocol test --seed 2 --out "$OUT/sim_test.csv"
"$PAMCTL" simulate --protocol manual --seed 3 --out "$OUT/sim_manual.csv"

for model in linear mlp lstm; do
  say "training the $model estimator (fast preset) on the train set"
  log_opt=()
  if grep -q -- '--log' <<<"$("$PAMCTL" train --help 2>/dev/null)"; then
    log_opt=(--log "$OUT/train_log_$model.csv")
  fi
  "$PAMCTL" train --model "$model" --preset fast --data "$OUT/sim_train.csv" \
    --out "$OUT/model_$model.json" "${log_opt[@]}"
done

models=(--model "$OUT/model_lstm.json" --model "$OUT/model_mlp.json" --model "$OUT/model_linear.json")
say "Table 2 analog: RMSE on the training loads (1.2, 1.7, 2.1, 2.6 N)"
"$PAMCTL" evaluate "${models[@]}" --data "$OUT/sim_train.csv"
say "Table 3 analog: RMSE on new loads (1.4, 1.9, 2.4 N)"
"$PAMCTL" evaluate "${models[@]}" --data "$OUT/sim_test.csv"
say "manual regulator, 1.5 N (paper: LSTM 0.80, MLP 1.13, linear 1.41 mm)"
"$PAMCTL" evaluate "${models[@]}" --data "$OUT/sim_manual.csv"

for model in linear mlp lstm; do
  for set in train test manual; do
    "$PAMCTL" predict --model "$OUT/model_$model.json" --data "$OUT/sim_$set.csv" \
      --out "$OUT/pred_${model}_$set.csv"
  done
done

# The paper trains on open-loop protocols; in the loop the controller drives the muscle along
# paths those protocols never visit (fast reversals, saturation), and the estimate degrades.
# A lab calibrates for the loop the same way it calibrates at all: with the laser still there,
# it closes the loop on the laser for eight minutes and trains on those runs too.
say "closed-loop calibration runs with the laser in the loop (4 training loads x 3 references)"
cal=()
for load in 1.2 1.7 2.1 2.6; do
  for ref in smooth-random triangle step; do
    f="$OUT/cal_${ref}_${load}.csv"
    "$PAMCTL" track --controller pid --estimator truth --reference "$ref" --load-n "$load" \
      --duration-s 40 --seed "$(( ${#cal[@]} / 2 + 11 ))" --out "$f" >/dev/null
    cal+=(--data "$f")
  done
done
say "training the lstm_loop estimator (fast preset) on the train set + the calibration runs"
log_opt=()
if grep -q -- '--log' <<<"$("$PAMCTL" train --help 2>/dev/null)"; then
  log_opt=(--log "$OUT/train_log_lstm_loop.csv")
fi
"$PAMCTL" train --model lstm --preset fast --data "$OUT/sim_train.csv" "${cal[@]}" \
  --out "$OUT/model_lstm_loop.json" "${log_opt[@]}"
# The rig knows its load (the hung weight, or the force gauge): given to the estimator as a
# third input it separates the load's microbending from the contraction's macrobending.
say "training the lstm_load estimator: lstm_loop's data, inputs pressure, fiber and load"
log_opt=()
if grep -q -- '--log' <<<"$("$PAMCTL" train --help 2>/dev/null)"; then
  log_opt=(--log "$OUT/train_log_lstm_load.csv")
fi
"$PAMCTL" train --model lstm --preset fast --data "$OUT/sim_train.csv" "${cal[@]}" \
  --inputs pressure_kpa fiber load_n --out "$OUT/model_lstm_load.json" "${log_opt[@]}"

say "closed loop on the estimate: triangle reference (0.05 Hz), new load 1.9 N, 60 s"
printf '%-34s %12s %12s %10s\n' "feedback / controller" "track [mm]" "estim [mm]" "max [mm]"
run_track() {  # name controller estimator
  local json
  json=$("$PAMCTL" track --controller "$2" --estimator "$3" --reference triangle --load-n 1.9 \
    --duration-s 60 --seed 4 --format json --out "$OUT/track_$1.csv")
  /usr/bin/python3 -c 'import json,sys; d=json.loads(sys.argv[2]); print("%-34s %12.3f %12.3f %10.3f" % (sys.argv[1], d["tracking_rmse_mm"], d.get("estimation_rmse_mm", float("nan")) or 0.0, d["max_error_mm"]))' "$1 / $2" "$json"
}
run_track truth_pid pid truth
run_track lstm_pid pid "$OUT/model_lstm.json"
run_track lstm_loop_pid pid "$OUT/model_lstm_loop.json"
run_track lstm_load_pid pid "$OUT/model_lstm_load.json"
run_track linear_pid pid "$OUT/model_linear.json"
run_track lstm_mpc mpc "$OUT/model_lstm.json"
run_track lstm_loop_mpc mpc "$OUT/model_lstm_loop.json"
run_track lstm_load_mpc mpc "$OUT/model_lstm_load.json"

say "figures and report"
PYTHONPATH="$PWD/build/default/bindings/python:$PWD/bindings/python" \
  /usr/bin/python3 -m pamctl.report "$OUT"
say "done: see $OUT/report.md"
