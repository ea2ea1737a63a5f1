#!/usr/bin/python3
"""Self-test of recorder/plots.py without the C++ tools: writes a synthetic `uvms-bag export`
CSV set (column names as dds/fields.hpp for_each_column flattens the IDL members: scalars by
name, arrays name[0], name[1], ...; booleans true/false, enums by name, strings quoted) into a
temporary folder, runs plots.py on it and checks the figures' data CSVs against the synthetic
recording, the "no data" cases, the exit codes and the run time.

usage: plots_test.py [--keep DIR] [--rows N]
"""
import argparse
import csv
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
PLOTS = os.path.normpath(os.path.join(HERE, "..", "..", "recorder", "plots.py"))
PY = "/usr/bin/python3"
PREFIX = ["recv_ns", "source_ns", "writer_seq"]

FIGS = ["ee_error", "ee_path_3d", "vehicle_velocity", "joint_velocity", "vehicle_acceleration",
        "joint_acceleration", "vehicle_forces", "joint_torques", "disturbance_estimate", "gains",
        "gains_k"]


def arr(name, n):
    return ["%s[%d]" % (name, i) for i in range(n)]


STATE = ["vehicle", "seq", "state_seq", "t_ns"] + arr("q", 12) + arr("dq", 12) + \
    arr("ddq", 12) + arr("nu", 6) + arr("quat", 4) + arr("tau_applied", 12) + \
    arr("ee_pose", 7) + ["energy", "flags"]
COMMAND = ["vehicle", "seq", "state_seq", "t_ns"] + arr("tau", 12) + \
    ["law", "gains_seq", "gains_instance", "flags"]
ESTIMATE = ["vehicle", "seq", "state_seq", "t_ns"] + arr("tau_c", 12)
REFERENCE = ["vehicle", "seq", "state_seq", "t_ns"] + arr("q_d", 12) + arr("dq_d", 12) + \
    arr("ddq_d", 12) + arr("ee_d", 3)
GAINS = ["vehicle", "instance", "seq", "state_seq", "t_ns"] + arr("p", 12) + arr("v", 12) + \
    arr("x11", 12) + arr("x12", 12) + arr("x22", 12) + arr("w1", 12) + arr("w2", 12) + \
    arr("lambda", 12) + ["gamma", "cost", "seed_cost", "feasible", "period_index",
                         "solve_time_ms", "evaluations", "algorithm"]
TRUTH = ["vehicle", "seq", "state_seq", "t_ns"] + arr("tau_ext", 12) + arr("tau_lumped", 12) + \
    arr("current", 3)
HEALTH = ["vehicle", "node", "seq", "state_seq", "t_ns", "node_state", "deadline_misses",
          "rejected_samples", "stale_inputs", "backlog", "pid", "text"]


def fmt(v):
    if isinstance(v, str):
        return v
    if isinstance(v, (bool, np.bool_)):
        return "true" if v else "false"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    return repr(float(v))


def write(path, cols, data):
    """data: {column: sequence}; rows written with the DDS prefix columns."""
    n = len(next(iter(data.values())))
    with open(path, "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(PREFIX + cols)
        for r in range(n):
            w.writerow([fmt(1700000000000000000 + r * 1000), fmt(1700000000000000000 + r * 999),
                        fmt(r + 1)] + [fmt(data[c][r]) for c in cols])


def min_jerk(s):
    s = np.clip(s, 0.0, 1.0)
    return 10 * s ** 3 - 15 * s ** 4 + 6 * s ** 5


def synth(d, rows):
    """A grasp-like run: 1 kHz states, ee on a min-jerk line to (-0.6, 1.2, 4) over 20 s."""
    rng = np.random.default_rng(7)
    k = np.arange(rows)
    t = k * 1e-3
    t_ns = (k * 1000000).astype(np.int64)
    T = rows * 1e-3
    ee0, obj = np.array([0.9, 0.0, 1.1]), np.array([-0.6, 1.2, 4.0])
    s = min_jerk(t / (2.0 * T / 3.0))
    ee_d = ee0 + s[:, None] * (obj - ee0)
    step5, step15 = (t >= T / 6).astype(float), (t >= T / 2).astype(float)
    err = 0.004 * np.column_stack([np.sin(2 * np.pi * t / T) * step5,
                                   -np.cos(3 * t) * 0.5, 0.3 * step15 * np.exp(-(t - T / 2))])
    ee = ee_d + err
    st = {"vehicle": np.zeros(rows, dtype=int), "seq": k, "state_seq": k, "t_ns": t_ns}
    for i in range(12):
        w = 0.2 + 0.05 * i
        st["q[%d]" % i] = 0.1 * np.sin(w * t + i)
        st["dq[%d]" % i] = 0.1 * w * np.cos(w * t + i)
        st["ddq[%d]" % i] = -0.1 * w * w * np.sin(w * t + i) + 0.02 * rng.standard_normal(rows)
        lim = 2000.0 if i < 6 else 500.0
        st["tau_applied[%d]" % i] = np.clip((0.3 + 0.06 * i) * lim * np.sin(0.5 * t + i)
                                            + 0.9 * lim * step5 * (i == 2), -lim, lim)
    for i in range(6):
        st["nu[%d]" % i] = st["dq[%d]" % i]
    for i, v in enumerate([0.0, 0.0, 0.0, 1.0]):
        st["quat[%d]" % i] = np.full(rows, v)
    for i in range(3):
        st["ee_pose[%d]" % i] = ee[:, i]
    for i in range(3, 7):
        st["ee_pose[%d]" % i] = np.full(rows, 0.5)
    st["energy"] = 100 + t
    st["flags"] = np.zeros(rows, dtype=int)
    write(os.path.join(d, "uvms_state.csv"), STATE, st)

    # The controller answers every state but the ones it skipped (a few, to test the join).
    ans = np.setdiff1d(k, k[5::997])
    ref = {"vehicle": np.zeros(len(ans), dtype=int), "seq": ans, "state_seq": ans,
           "t_ns": t_ns[ans]}
    for i in range(12):
        ref["q_d[%d]" % i] = st["q[%d]" % i][ans]
        ref["dq_d[%d]" % i] = st["dq[%d]" % i][ans]
        ref["ddq_d[%d]" % i] = st["ddq[%d]" % i][ans]
    for i in range(3):
        ref["ee_d[%d]" % i] = ee_d[ans, i]
    write(os.path.join(d, "uvms_reference.csv"), REFERENCE, ref)

    # Gains: one solution every T/15 s from instance 0 (and an infeasible one from instance 1);
    # the controller switches 50 steps after each solve's state, defaults before the first.
    solves = np.arange(rows // 15, rows, rows // 15)
    ng = len(solves)
    g = {"vehicle": np.zeros(ng + 1, dtype=int), "instance": np.r_[np.zeros(ng, dtype=int), 1],
         "seq": np.r_[np.arange(1, ng + 1), 1], "state_seq": np.r_[solves, solves[3]],
         "t_ns": np.r_[t_ns[solves], t_ns[solves[3]]]}
    for m, base in (("p", 4.0), ("v", 4.0), ("lambda", 20.0)):
        for i in range(12):
            g["%s[%d]" % (m, i)] = base * (1 + 0.1 * i) * (1 + 0.2 * np.sin(np.arange(ng + 1)))
    # X_i positive definite and W_i varying from message to message, so K = W X^-1 varies too.
    j = np.arange(ng + 1)
    for i in range(12):
        g["x11[%d]" % i] = 0.2 + 0.01 * i + 0.05 * np.sin(j)
        g["x12[%d]" % i] = 0.05 * np.cos(j + i)
        g["x22[%d]" % i] = np.full(ng + 1, 0.5 + 0.02 * i)
        g["w1[%d]" % i] = -(50.0 + 5 * i) * (1 + 0.1 * np.sin(j))
        g["w2[%d]" % i] = -(10.0 + i) * (1 + 0.2 * np.cos(j))
    g["gamma"] = 0.7 + 0.05 * np.cos(np.arange(ng + 1))
    g["cost"] = g["gamma"] * 2
    g["seed_cost"] = g["cost"] * (1 + 0.1 * np.sin(j))  # some below their seed, some not
    g["feasible"] = np.r_[np.ones(ng, dtype=bool), False]
    g["period_index"] = np.arange(ng + 1)
    g["solve_time_ms"] = np.full(ng + 1, 12.5)
    g["evaluations"] = np.full(ng + 1, 5000)
    g["algorithm"] = ["ALG_WOLF_PACK"] * (ng + 1)
    write(os.path.join(d, "uvms_gains.csv"), GAINS, g)
    in_use = np.zeros(len(ans), dtype=int)
    for j, sv in enumerate(solves):
        in_use[ans >= sv + 50] = j + 1
    cmd = {"vehicle": np.zeros(len(ans), dtype=int), "seq": ans, "state_seq": ans,
           "t_ns": t_ns[ans], "law": ["LAW_PROPOSED"] * len(ans), "gains_seq": in_use,
           "gains_instance": np.zeros(len(ans), dtype=int), "flags": np.zeros(len(ans), dtype=int)}
    for i in range(12):
        cmd["tau[%d]" % i] = st["tau_applied[%d]" % i][ans]
    write(os.path.join(d, "uvms_command.csv"), COMMAND, cmd)

    # Disturbance (DESIGN.md section 8 steps) and an NDO estimate lagging it (1/20 s).
    lump = np.zeros((rows, 12))
    lump[:, :3] = 200 * step5[:, None] * (1 - step15[:, None]) + \
        np.array([-200, 150, -100]) * step15[:, None]
    lump[:, 3:6] = 50 * step5[:, None] * (1 - step15[:, None]) + \
        np.array([-50, 30, 40]) * step15[:, None]
    lump[:, 6:] = 10 * (t >= T / 3)[:, None]
    est = np.zeros_like(lump)
    a = 1 - math.exp(-20 * 1e-3)
    for r in range(1, rows):
        est[r] = est[r - 1] + a * (lump[r - 1] - est[r - 1])
    tr = {"vehicle": np.zeros(rows, dtype=int), "seq": k, "state_seq": k, "t_ns": t_ns}
    es = {"vehicle": np.zeros(rows, dtype=int), "seq": k, "state_seq": k, "t_ns": t_ns}
    for i in range(12):
        tr["tau_ext[%d]" % i] = lump[:, i]
        tr["tau_lumped[%d]" % i] = lump[:, i]
        es["tau_c[%d]" % i] = est[:, i]
    for i in range(3):
        tr["current[%d]" % i] = np.zeros(rows)
    write(os.path.join(d, "uvms_truth.csv"), TRUTH, tr)
    write(os.path.join(d, "uvms_estimate.csv"), ESTIMATE, es)

    h = {"vehicle": [0, 0], "node": ['"plant"', '"controller"'], "seq": [1, 2],
         "state_seq": [0, 1000], "t_ns": [0, 10 ** 9], "node_state": ["NODE_RUNNING"] * 2,
         "deadline_misses": [0, 0], "rejected_samples": [0, 0], "stale_inputs": [0, 0],
         "backlog": [0, 0], "pid": [11, 12], "text": ['"ok, running"', '"gains, a, b"']}
    write(os.path.join(d, "uvms_health.csv"), HEALTH, h)
    # The gains seq in use at every state: a state the controller skipped keeps the one before.
    use = np.zeros(rows, dtype=int)
    use[ans] = in_use
    for sk in np.setdiff1d(k, ans):
        use[sk] = use[sk - 1]
    return {"t": t, "ee": ee, "ee_d": ee_d, "ans": ans, "state": st, "lump": lump, "est": est,
            "gains": g, "solves": solves, "ng": ng, "use": use}


def run(csv_dir, out_dir, *extra):
    t0 = time.monotonic()
    p = subprocess.run([PY, PLOTS, csv_dir, out_dir] + list(extra), capture_output=True,
                       text=True)
    return p, time.monotonic() - t0


def load(out_dir, name):
    path = os.path.join(out_dir, name + ".csv")
    with open(path) as f:
        header = f.readline().strip().split(",")
    a = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return header, a


FAILS = []


def check(cond, what):
    print("%s %s" % ("ok  " if cond else "FAIL", what))
    if not cond:
        FAILS.append(what)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--keep", help="write the CSVs and plots here and keep them")
    ap.add_argument("--rows", type=int, default=30000, help="states (1 kHz; default 30000)")
    a = ap.parse_args()
    root = a.keep or tempfile.mkdtemp(prefix="plots_test_")
    csv_dir, out = os.path.join(root, "csv"), os.path.join(root, "plots")
    for d in (csv_dir, out):
        shutil.rmtree(d, ignore_errors=True)
        os.makedirs(d)
    syn = synth(csv_dir, a.rows)

    p, secs = run(csv_dir, out)
    check(p.returncode == 0, "full run exits 0 (stderr: %s)" % p.stderr.strip())
    check(secs < 20, "full run of %d rows in %.1f s (< 20 s)" % (a.rows, secs))
    lines = [l for l in p.stdout.splitlines() if l.startswith("wrote ")]
    check(len(lines) == len(FIGS), "one line per figure (%d)" % len(lines))
    for f in FIGS:
        check(os.path.getsize(os.path.join(out, f + ".png")) > 10000, f + ".png written")
        check(os.path.isfile(os.path.join(out, f + ".csv")), f + ".csv written")

    # ee_error: state ee_pose - reference ee_d, at the states the reference answered.
    h, e = load(out, "ee_error")
    check(h[:2] == ["state_seq", "t_s"] and h[2] == "err_x_mm", "ee_error header %s" % h)
    check(len(e) <= 5001, "ee_error decimated to %d rows" % len(e))
    seq = e[:, 0].astype(int)
    check(np.isin(seq, syn["ans"]).all(), "ee_error only at states with a reference")
    want = (syn["ee"][seq] - syn["ee_d"][seq]) * 1e3
    check(np.allclose(e[:, 2:5], want, atol=1e-9), "ee_error values = ee_pose - ee_d (mm)")
    check(np.allclose(e[:, 1], syn["t"][seq]), "ee_error time = t_ns / 1e9")
    step = int(e[0, -1])
    check(step == math.ceil(len(syn["ans"]) / 5000.0), "ee_error decim_step %d" % step)

    h, e = load(out, "ee_path_3d")
    seq = e[:, 0].astype(int)
    check(np.allclose(e[:, 2:5], syn["ee"][seq]), "ee_path_3d actual = state ee_pose")
    m = np.isin(seq, syn["ans"])
    check(np.allclose(e[m, 5:8], syn["ee_d"][seq[m]]) and np.isnan(e[~m, 5]).all(),
          "ee_path_3d desired = reference ee_d, nan where none")
    check(seq[0] == 0 and seq[-1] == a.rows - 1, "ee_path_3d keeps first and last state")

    st = syn["state"]
    for name, member, dofs in [("vehicle_velocity", "dq", range(6)),
                               ("joint_velocity", "dq", range(6, 12)),
                               ("vehicle_acceleration", "ddq", range(6)),
                               ("joint_acceleration", "ddq", range(6, 12)),
                               ("vehicle_forces", "tau_applied", range(6)),
                               ("joint_torques", "tau_applied", range(6, 12))]:
        h, e = load(out, name)
        seq = e[:, 0].astype(int)
        got = e[:, 2:2 + len(dofs)]
        want = np.column_stack([st["%s[%d]" % (member, i)][seq] for i in dofs])
        check(np.allclose(got, want), "%s = state %s %s (%s)" % (name, member, list(dofs),
                                                                 ",".join(h[2:4])))
    h, e = load(out, "vehicle_forces")
    check(h[-3:] == ["limit_N", "limit_N_m", "decim_step"] and e[0, -3] == 2000 and
          e[0, -2] == 2000, "vehicle_forces limits 2000 N / 2000 N m")
    h, e = load(out, "joint_torques")
    check(h[-2] == "limit_N_m" and e[0, -2] == 500, "joint_torques limit 500 N m")

    h, e = load(out, "disturbance_estimate")
    seq = e[:, 0].astype(int)
    check(np.allclose(e[:, 2:14], syn["lump"][seq]) and np.allclose(e[:, 14:26], syn["est"][seq]),
          "disturbance_estimate = truth tau_lumped and estimate tau_c")

    h, e = load(out, "gains")
    ng = syn["ng"]
    check(len(e) == ng + 1, "gains: one row per gains message (%d)" % len(e))
    used = np.isfinite(e[:, h.index("t_in_use_s")])
    check(int(used.sum()) == ng, "gains: %d messages in use, the infeasible one not" % used.sum())
    first = e[used][np.argsort(e[used][:, h.index("t_in_use_s")])][0]
    check(abs(first[h.index("t_in_use_s")] - syn["t"][syn["solves"][0] + 50]) < 2e-3,
          "gains: first in use 50 steps after its solve")
    check(np.allclose(np.sort(e[:, h.index("gamma")]), np.sort(syn["gains"]["gamma"])),
          "gains: gamma values")
    gs = syn["gains"]
    order = np.lexsort((e[:, h.index("seq")], e[:, h.index("instance")]))
    sorted_syn = np.lexsort((gs["seq"], gs["instance"]))
    check(np.allclose(e[order, h.index("seed_cost")], gs["seed_cost"][sorted_syn]),
          "gains: seed_cost values")

    # gains_k: the gains in use at each state, K = W X^-1 of that message, the eq. 39 margin.
    h, e = load(out, "gains_k")
    seq = e[:, 0].astype(int)
    check(h[:4] == ["state_seq", "t_s", "gains_instance", "gains_seq"] and
          h[-3:] == ["margin_vehicle", "margin_joints", "decim_step"] and len(h) == 4 + 48 + 3,
          "gains_k header %s ... %s" % (h[:4], h[-3:]))
    check(len(e) <= 5001 and seq[0] == 0 and seq[-1] == a.rows - 1,
          "gains_k decimated to %d rows, first and last state kept" % len(e))
    gseq = e[:, h.index("gains_seq")]
    check(np.array_equal(gseq, syn["use"][seq]),
          "gains_k: gains_seq in use = command gains_seq (skipped states keep the one before)")
    dflt = gseq == 0
    check(dflt.any() and np.isnan(e[dflt, h.index("p_x_per_s2")]).all() and
          np.isnan(e[dflt, h.index("gains_instance")]).all(),
          "gains_k: no gain values while on the scenario defaults")
    on = ~dflt
    r = gseq[on].astype(int) - 1  # instance 0's message seq j + 1 is row j of the synthetic file
    ok_p = np.allclose(e[on, h.index("p_x_per_s2"):h.index("p_x_per_s2") + 12],
                       np.column_stack([gs["p[%d]" % i][r] for i in range(12)]))
    ok_v = np.allclose(e[on, h.index("v_x_per_s"):h.index("v_x_per_s") + 12],
                       np.column_stack([gs["v[%d]" % i][r] for i in range(12)]))
    check(ok_p and ok_v and (e[on, h.index("gains_instance")] == 0).all(),
          "gains_k: p, v of the message in use")
    k_e, k_de = np.zeros((len(r), 12)), np.zeros((len(r), 12))
    for i in range(12):
        for n, m in enumerate(r):
            X = np.array([[gs["x11[%d]" % i][m], gs["x12[%d]" % i][m]],
                          [gs["x12[%d]" % i][m], gs["x22[%d]" % i][m]]])
            W = np.array([[gs["w1[%d]" % i][m], gs["w2[%d]" % i][m]]])
            K = W @ np.linalg.inv(X)
            k_e[n, i], k_de[n, i] = K[0, 0], K[0, 1]
    c_e, c_de = h.index("K_e_x_per_s2"), h.index("K_de_x_per_s")
    check(h[c_e + 11] == "K_e_j6_per_s2" and h[c_de + 11] == "K_de_j6_per_s",
          "gains_k: K columns in DOF order")
    check(np.allclose(e[on, c_e:c_e + 12], k_e, rtol=1e-9, atol=1e-9) and
          np.allclose(e[on, c_de:c_de + 12], k_de, rtol=1e-9, atol=1e-9),
          "gains_k: K_e, K_de = W X^-1 of the message in use")
    tau = np.column_stack([st["tau_applied[%d]" % i][seq] for i in range(12)])
    want_v = 1 - np.abs(tau[:, :6]).max(axis=1) / 2000.0
    want_j = 1 - np.abs(tau[:, 6:]).max(axis=1) / 500.0
    got_v, got_j = e[:, h.index("margin_vehicle")], e[:, h.index("margin_joints")]
    check(np.allclose(got_v, want_v, atol=1e-12) and np.allclose(got_j, want_j, atol=1e-12),
          "gains_k: margins = 1 - max|tau_applied| / eq. 39 limit per group")
    check((got_v <= 1e-9).any() and (got_v > 0.05).any(),
          "gains_k: the saturated heave force brings the vehicle margin to 0, not always")

    # Missing optional topics: no-data figures, exit 0.
    part = os.path.join(root, "csv_part")
    shutil.rmtree(part, ignore_errors=True)
    os.makedirs(part)
    for f in ("uvms_state.csv", "uvms_reference.csv", "uvms_command.csv"):
        shutil.copy(os.path.join(csv_dir, f), part)
    with open(os.path.join(part, "uvms_gains.csv"), "w") as f:
        f.write(",".join(PREFIX + GAINS) + "\n")  # header only: a run without optimiser
    out2 = os.path.join(root, "plots_part")
    p, _ = run(part, out2)
    check(p.returncode == 0, "without truth, estimate, gains rows: exit 0 (%s)" % p.stderr.strip())
    with open(os.path.join(out2, "gains.csv")) as f:
        txt = f.read()
    check(txt.count("\n") == 1 and txt.startswith("t_s,"), "gains.csv: header only")
    with open(os.path.join(out2, "disturbance_estimate.csv")) as f:
        check(f.read().count("\n") == 1, "disturbance_estimate.csv: header only")
    check("no optimiser gains" in p.stdout, "gains figure says no optimiser gains")
    h, e = load(out2, "gains_k")
    check(len(e) > 0 and np.isnan(e[:, h.index("K_e_x_per_s2")]).all() and
          np.isfinite(e[:, h.index("margin_joints")]).all(),
          "gains_k without gains rows: no gains, the torque margin still drawn")

    # An older recording: uvms_gains.csv without seed_cost still gives every figure, exit 0.
    old = os.path.join(root, "csv_old")
    shutil.rmtree(old, ignore_errors=True)
    shutil.copytree(csv_dir, old)
    with open(os.path.join(csv_dir, "uvms_gains.csv"), newline="") as f:
        recs = list(csv.reader(f))
    drop = recs[0].index("seed_cost")
    with open(os.path.join(old, "uvms_gains.csv"), "w", newline="") as f:
        csv.writer(f, lineterminator="\n").writerows([r[:drop] + r[drop + 1:] for r in recs])
    out3 = os.path.join(root, "plots_old")
    p, _ = run(old, out3)
    check(p.returncode == 0, "without seed_cost: exit 0 (%s)" % p.stderr.strip())
    check(p.stdout.count("wrote ") == len(FIGS) and
          all(os.path.isfile(os.path.join(out3, f + ext)) for f in FIGS for ext in (".png", ".csv")),
          "without seed_cost: every figure and its CSV written")
    h, e = load(out3, "gains")
    check(len(e) == syn["ng"] + 1 and np.isnan(e[:, h.index("seed_cost")]).all() and
          np.isfinite(e[:, h.index("cost")]).all(), "without seed_cost: gains.csv seed_cost nan")

    # No state: exit 2, one line.
    empty = os.path.join(root, "csv_empty")
    os.makedirs(empty, exist_ok=True)
    p, _ = run(empty, os.path.join(root, "plots_empty"))
    check(p.returncode == 2 and len(p.stderr.strip().splitlines()) == 1,
          "no uvms_state.csv: exit 2, one line: %s" % p.stderr.strip())

    # A reference without ee_d: the column is named, exit 1, the other figures still written.
    bad = os.path.join(root, "csv_bad")
    shutil.rmtree(bad, ignore_errors=True)
    os.makedirs(bad)
    shutil.copy(os.path.join(csv_dir, "uvms_state.csv"), bad)
    with open(os.path.join(bad, "uvms_reference.csv"), "w") as f:
        f.write("recv_ns,source_ns,writer_seq,vehicle,seq,state_seq,t_ns\n1,1,1,0,0,0,0\n")
    p, _ = run(bad, os.path.join(root, "plots_bad"))
    check(p.returncode == 1 and "ee_d[0]" in p.stderr, "missing column named: %s"
          % p.stderr.strip().splitlines()[:1])
    check(p.stdout.count("wrote ") == len(FIGS) - 2, "the other figures still written")

    p = subprocess.run([PY, PLOTS, "--help"], capture_output=True, text=True)
    check(p.returncode == 0 and "ee_error.png" in p.stdout, "--help")

    print("%s (%d failed); output in %s" % ("FAILED" if FAILS else "passed", len(FAILS), root))
    if not a.keep and not FAILS:
        shutil.rmtree(root)
    return 1 if FAILS else 0


if __name__ == "__main__":
    sys.exit(main())
