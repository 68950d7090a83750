#!/usr/bin/python3
"""PID and MPC on simulated rigs other than the paper's (issue 4: build for the general case).

    cmake --build --preset default --target pamctl_python
    /usr/bin/python3 tests/bench/controllers/other_rigs.py [--rigs paper slow sticky fast]
                     [--creep-compensation A] [--tuned]

Each rig is SimulatorParams.paper() with some fields changed (see RIGS). It is identified from
its own training set at 100 Hz (pamctl.identify_plant, as `pamctl identify`), and then closed
on the truth with the PID preset (feedforward from that model) and the MPC preset (that model),
60 s per run, triangle, smooth random and steps (ramped at 10 mm/s), 1.2 and 2.6 N, seed 1.
It prints the identified regulator and length dynamics, and per run the tracking RMSE, the
step overshoot, the steps settled within 3 s and the MPC's fallback ticks. About 3 minutes on
two cores. With --tuned, the PID column is run twice, with the preset's gains and with those
pamctl.tune_pid() finds for the rig's identified model (as `pamctl identify` writes them), and
the ratio tuned / preset is printed.
"""
import argparse
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.join(HERE, "..", "..", "..")
sys.path.insert(0, os.path.join(ROOT, "build", "default", "bindings", "python"))
import pamctl  # noqa: E402


# Each rig: the fields of SimulatorParams.paper().regulator and .muscle it changes.
RIGS = {
    "paper": {},
    "slow": {"regulator": {"dead_time_s": 0.15, "fill_time_constant_s": 0.5,
                           "exhaust_time_constant_s": 0.35},
             "muscle": {"creep_fraction": 0.15, "creep_time_constant_s": 8.0}},
    "sticky": {"muscle": {"friction_play_mm": [1.5, 3.5, 6.0], "max_contraction_mm": 20.0,
                          "saturation_kpa": 110.0}},
    "fast": {"regulator": {"dead_time_s": 0.03, "fill_time_constant_s": 0.12,
                           "exhaust_time_constant_s": 0.10},
             "muscle": {"creep_fraction": 0.45, "creep_time_constant_s": 2.0,
                        "friction_play_mm": [0.5, 1.0, 2.0]}},
}


def rig_params(name):
    p = pamctl.SimulatorParams.paper()
    for part, fields in RIGS[name].items():
        # The nested structs come back by value: change the copy and assign it back.
        sub = getattr(p, part)
        for field, value in fields.items():
            setattr(sub, field, value)
        setattr(p, part, sub)
    p.validate()
    return p


def run(params, model, controller, reference, load, creep_compensation, gains=None):
    if controller == "pid":
        g = pamctl.PidGains.simulated_rig()
        for name, value in (gains or {}).items():  # the tuned fields
            setattr(g, name, value)
        if creep_compensation is not None:
            g.creep_compensation = creep_compensation
        if reference == "step":
            g.reference_rate_mm_per_s = 10.0
        ctl = pamctl.PidController(g, model)
    else:
        s = pamctl.MpcSettings.simulated_rig()
        s.deadline_ms = 1000.0  # control quality, not the machine's load
        if reference == "step":
            s.reference_rate_mm_per_s = 10.0
        ctl = pamctl.MpcController(model, s)
    loop = pamctl.ClosedLoop(pamctl.RigSimulator(params, 1), pamctl.TruthEstimator(), ctl,
                             pamctl.make_reference(reference, pamctl.ReferenceSettings()),
                             pamctl.ClosedLoopSettings())
    summary = loop.run(seed=1, load=load)
    run.last_rmse = summary.tracking_rmse_mm
    cell = "%.3f" % summary.tracking_rmse_mm
    if reference == "step":
        settled = sum(1 for st in summary.steps
                      if st["settling_s"] is not None and st["settling_s"] <= 3.0)
        cell += " ov %.2f set %d/%d" % (summary.max_overshoot_mm, settled, len(summary.steps))
    if summary.fallback_ticks:
        cell += " fallbacks %d" % summary.fallback_ticks
    return cell


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rigs", nargs="+", default=list(RIGS), choices=list(RIGS))
    ap.add_argument("--creep-compensation", type=float, default=None,
                    help="PidGains.creep_compensation (default: the preset's)")
    ap.add_argument("--tuned", action="store_true",
                    help="also run the PID with the gains tune_pid() finds for the model")
    a = ap.parse_args()
    for name in a.rigs:
        params = rig_params(name)
        opts = pamctl.SimulateOptions(seed=1)
        opts.params = params
        opts.rate_hz = 100.0
        model = pamctl.identify_plant(pamctl.simulate_set("train", opts), name)
        print("%s: dead time %.3f s, lags %.3f / %.3f s, creep %.2f with %.1f s, "
              "hysteresis plays %d, static map RMSE %.2f mm" %
              (name, model.dead_time_s, model.pressure_lag_s, model.exhaust_lag_s,
               model.creep_fraction, model.creep_time_s, len(model.hysteresis_play_mm),
               model.fit_static_rmse_mm), flush=True)
        tuned = None
        if a.tuned:
            g = pamctl.tune_pid(model).gains
            tuned = {f: getattr(g, f) for f in ("kp_kpa_per_mm", "ki_kpa_per_mm_s",
                                                "kd_kpa_s_per_mm", "feedforward_lead_s")}
            print("  tuned PID: kp %.1f kPa/mm, ki %.1f kPa/(mm s), kd %.2f kPa s/mm, lead %.2f s"
                  % tuple(tuned.values()), flush=True)
        for reference in ("triangle", "smooth-random", "step"):
            for load in (1.2, 2.6):
                cells = ["pid " + run(params, model, "pid", reference, load, a.creep_compensation)]
                if tuned is not None:
                    preset = run.last_rmse
                    cell = run(params, model, "pid", reference, load, a.creep_compensation, tuned)
                    cells.append("tuned %s (x%.2f)" % (cell, run.last_rmse / preset))
                cells.append("mpc " + run(params, model, "mpc", reference, load,
                                          a.creep_compensation))
                print("  %-13s %.1f N: %s" % (reference, load, " | ".join(cells)), flush=True)

if __name__ == "__main__":
    main()
