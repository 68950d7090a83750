#!/bin/bash
# Usage: LSTM=lstm.json LINEAR=linear.json SEEDS="1 2" tests/bench/controllers/targets.sh
# One line per run: controller estimator reference load seed rmse est_rmse max_err
# max_overshoot max_settling solve_median_ms solve_p99_ms max_estimate_overshoot
# max_estimate_settling (the last two: of the estimated length, what the controller sees).
# The MPC gets a 1 s deadline so that the figures measure control quality, not the load of
# the machine.
# Targets of issue 4 §5 on the simulator, 60 s runs at 10 Hz. STEP_RATE=10 gives the step
# runs --reference-rate-mm-s 10 (both controllers; other references are left alone).
P=${PAMCTL:-build/default/bin/pamctl}
for est in truth ${LSTM:-lstm.json} ${LINEAR:-linear.json}; do
 seeds=${SEEDS:-1}
 [ "$est" = truth ] && seeds=1
 for ref in triangle smooth-random step; do
  for load in 1.2 1.7 2.1 2.6; do
   for seed in $seeds; do
    for c in pid mpc; do
     extra=""; [ $c = mpc ] && extra="--deadline-ms 1000"
     [ -n "$STEP_RATE" ] && [ $ref = step ] && extra="$extra --reference-rate-mm-s $STEP_RATE"
     j=$($P track --controller $c --estimator $est --reference $ref --load-n $load --seed $seed $extra --format json --out ${TMPDIR:-/tmp}/pamctl_track_$$.csv)
     echo "$c $(basename $est .json) $ref $load $seed $(echo "$j" | /usr/bin/python3 -c 'import json,sys; j=json.load(sys.stdin); print("%.3f %.3f %.3f %s %s %.2f %.2f %s %s" % (j["tracking_rmse_mm"], j["estimation_rmse_mm"], j["max_error_mm"], j["max_overshoot_mm"], j["max_settling_s"], j["solve_ms_median"], j["solve_ms_p99"], j["max_estimate_overshoot_mm"], j["max_estimate_settling_s"]))')"
    done
   done
  done
 done
done
