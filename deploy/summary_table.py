#!/usr/bin/python3
"""Prints the figures of a run's summary.json as a table (deploy/demo).

usage: summary_table.py RUN_DIR/summary.json

Every key of DESIGN.md section 8 is listed; a figure the run did not produce (its node does
not exist yet or measured nothing) shows as "-", never as a number.
"""
import json
import sys

KEYS = [
    ("scenario", ""), ("law", ""), ("algorithm", ""), ("clock", ""), ("seed", ""),
    ("deterministic", ""), ("outcome", ""), ("sim_duration_s", "s"), ("wall_s", "s"),
    ("real_time_factor", "x"), ("steps", ""), ("ee_error_rms_m", "m"),
    ("ee_error_final_m", "m"), ("ee_error_max_m", "m"), ("ee_error_max_after_step_m", "m"), ("tau_max_abs", "N, N m"),
    ("tau_limit_violations", ""), ("saturated_steps", ""), ("hinf_torque_share", ""), ("degraded_steps", ""),
    ("deadline_misses", ""), ("gains_updates", ""), ("gamma", ""),
    ("optimizer_solve_ms", "ms"), ("optimizer_evals", ""), ("optimizer_solves", ""), ("optimizer_below_seed", ""), ("estimate_error_rms", "N, N m"),
    ("loop_latency_us", "us"),
]


def fmt(v):
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return "%.4g" % v
    if isinstance(v, list):
        return "[" + ", ".join(fmt(x) for x in v) + "]"
    if isinstance(v, dict):
        return ", ".join("%s %s" % (k, fmt(x)) for k, x in v.items())
    return str(v)


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    try:
        with open(sys.argv[1]) as f:
            s = json.load(f)
    except (OSError, ValueError) as e:
        sys.exit("summary_table.py: %s: %s" % (sys.argv[1], e))
    width = max(len(k) for k, _ in KEYS)
    for key, unit in KEYS:
        label = key + (" (%s)" % unit if unit else "")
        print("  %-*s  %s" % (width + 10, label, fmt(s.get(key))))
    topics = s.get("topics", {})
    if topics:
        print("  topics (published / recorded / lost):")
        for name, t in sorted(topics.items()):
            print("    %-16s %s / %s / %s" % (name, fmt(t.get("published")), fmt(t.get("recorded")),
                                             fmt(t.get("lost"))))
    rec = s.get("recorder")
    if rec:
        print("  recorder: %s rows, %.1f MB payload, backlog max %s, cpu share %s; check %s" % (
            fmt(rec.get("rows")), (rec.get("payload_bytes") or 0) / 1e6, fmt(rec.get("backlog_max")),
            fmt(rec.get("cpu_share")), "ok" if (s.get("recording_check") or {}).get("ok") else
            fmt((s.get("recording_check") or {}).get("mismatches"))))
    procs = s.get("processes", {})
    if procs:
        print("  processes: " + "; ".join(
            "%s exit %s, restarts %s" % (n, fmt(p.get("exit_code")), p.get("restarts"))
            for n, p in procs.items()))


if __name__ == "__main__":
    main()
