#!/usr/bin/python3
"""Checks that two lockstep runs have the same figures to the last bit (deploy/multihost-demo).

usage: compare_runs.py A/summary.json B/summary.json

The simulated figures (tracking errors, torques, gains switches, optimiser solutions, the
observer's estimate error, step counts) must be equal as JSON values; wall-clock figures
(wall_s, real-time factor, latencies, solve times, the recorder's timings) may differ. Both
runs must be complete: outcome completed, deterministic, recording check ok. Exit 0 if so,
1 with one line per difference otherwise.
"""
import json
import sys

# The simulated (deterministic) figures of summary.json (DESIGN.md section 8).
SIMULATED = [
    "sim_duration_s", "steps", "ee_error_rms_m", "ee_error_final_m", "ee_error_max_m",
    "ee_error_max_after_step_m", "tau_max_abs", "tau_limit_violations", "saturated_steps",
    "hinf_torque_share", "degraded_steps", "gains_updates", "gamma", "optimizer_evals",
    "optimizer_solves", "optimizer_below_seed", "estimate_error_rms", "rejected_commands",
]


def main(argv):
    if len(argv) != 3:
        print(__doc__.strip().splitlines()[2], file=sys.stderr)
        return 2
    runs = []
    for path in argv[1:]:
        try:
            with open(path) as f:
                runs.append(json.load(f))
        except (OSError, ValueError) as e:
            print(f"compare_runs.py: {path}: {e}", file=sys.stderr)
            return 2
    problems = []
    for path, s in zip(argv[1:], runs):
        if s.get("outcome") != "completed":
            problems.append(f"{path}: outcome {s.get('outcome')}")
        if s.get("deterministic") is not True:
            problems.append(f"{path}: not deterministic")
        if not s.get("recording_check", {}).get("ok", False):
            problems.append(f"{path}: recording check {s.get('recording_check')}")
    a, b = runs
    compared = 0
    for k in SIMULATED:
        if k not in a and k not in b:
            continue
        compared += 1
        if a.get(k) != b.get(k):
            problems.append(f"{k}: {a.get(k)} != {b.get(k)}")
    for p in problems:
        print("compare_runs.py: " + p)
    if problems:
        return 1
    print(f"compare_runs.py: bit-identical ({compared} simulated figures), both recorded completely")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
