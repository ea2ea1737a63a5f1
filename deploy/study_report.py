#!/usr/bin/python3
"""The results of a study run by `uvms-compose study`: DIR/results.md, DIR/results.json and
the overlay figures in DIR/figures/ (each PNG with the data it draws as CSV).

usage: study_report.py DIR/study.json

kind runs: one row per member with the mean and spread (sample standard deviation, min..max)
over its completed seeds of the figures in each run's summary.json; overlays of the members'
end-effector errors (their first seed, as in the paper, plus |e| over every seed) and 3-D
paths; the detail member's own velocity, acceleration and force plots (Figs. 12-14).
kind compare: one row per optimiser from compare.json (time per solve, gamma and cost ratios
to `reference`, spread over the repeats) and the Fig. 8 plot.
"""
import csv
import json
import math
import os
import re
import shutil
import sys

PROG = "study_report.py"
GROUPS = [("vehicle force", "N", range(0, 3)), ("vehicle moment", "N m", range(3, 6)),
          ("joint torque", "N m", range(6, 12))]


def fail(msg, code=1):
    print("%s: %s" % (PROG, msg), file=sys.stderr)
    sys.exit(code)


def load_json(path):
    with open(path) as f:
        return json.load(f)


def stats(values):
    """mean, sample sd (0 for one value), min, max, n of the finite values; None if none."""
    v = [float(x) for x in values if x is not None and math.isfinite(float(x))]
    if not v:
        return None
    n = len(v)
    mean = sum(v) / n
    sd = math.sqrt(sum((x - mean) ** 2 for x in v) / (n - 1)) if n > 1 else 0.0
    return {"mean": mean, "sd": sd, "min": min(v), "max": max(v), "n": n}


def g(x, digits=3):
    if x is None:
        return "-"
    if isinstance(x, float) and not math.isfinite(x):
        return "inf"
    if x == 0:
        return "0"
    return "%.*g" % (digits, x)


def cell(s, scale=1.0, spread=True, digits=3):
    """'mean ± sd' (and 'min..max' when the values differ) of a stats dict."""
    if s is None:
        return "-"
    text = g(s["mean"] * scale, digits)
    if spread and s["n"] > 1:
        text += " ± " + g(s["sd"] * scale, 2)
        if s["max"] > s["min"]:
            text += " (%s..%s)" % (g(s["min"] * scale, digits), g(s["max"] * scale, digits))
    return text


def tau_limits(run_dir):
    """plant.tau_max of the run's scenario.resolved.yaml (12 values) or None."""
    try:
        with open(os.path.join(run_dir, "scenario.resolved.yaml")) as f:
            for line in f:
                m = re.match(r"\s*tau_max:\s*\[(.*)\]", line)
                if m:
                    vals = [float(x) for x in m.group(1).split(",")]
                    if len(vals) == 12:
                        return vals
    except OSError:
        pass
    return None


def read_csv(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    if not rows:
        return [], {}
    header = rows[0]
    cols = {h: [] for h in header}
    for r in rows[1:]:
        if r and not r[0].startswith("#"):
            for h, x in zip(header, r):
                try:
                    cols[h].append(float(x))
                except ValueError:
                    cols[h].append(float("nan"))
    return header, cols


class Out:
    def __init__(self, folder):
        self.folder = folder
        os.makedirs(folder, exist_ok=True)
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        self.plt = plt
        self.files = []

    def save(self, fig, name, header, rows):
        png = os.path.join(self.folder, name + ".png")
        fig.savefig(png, dpi=110)
        self.plt.close(fig)
        with open(os.path.join(self.folder, name + ".csv"), "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(header)
            w.writerows(rows)
        self.files.append(name + ".png")


def member_runs(study, member):
    """(seed, dir, summary) of the member's completed runs."""
    out = []
    for r in member["runs"]:
        if r.get("rc") != 0:
            continue
        try:
            s = load_json(os.path.join(r["dir"], "summary.json"))
        except (OSError, ValueError):
            continue
        if s.get("outcome") == "completed":
            out.append((r["seed"], r["dir"], s))
    return out


def runs_rows(study):
    rows = []
    for m in study["members"]:
        runs = member_runs(study, m)
        row = {"name": m["name"], "label": m["label"], "paper": m.get("paper", ""),
               "runs": len(runs), "attempted": len(m["runs"]),
               "seeds": [seed for seed, _, _ in runs]}
        summ = [s for _, _, s in runs]

        def pick(key, sub=None):
            vals = []
            for s in summ:
                v = s.get(key)
                if sub is not None:
                    v = v.get(sub) if isinstance(v, dict) else None
                vals.append(v)
            return stats(vals)

        row["ee_error_rms_m"] = pick("ee_error_rms_m")
        row["ee_error_final_m"] = pick("ee_error_final_m")
        row["ee_error_max_m"] = pick("ee_error_max_m")
        row["ee_error_max_after_step_m"] = pick("ee_error_max_after_step_m")
        row["hinf_share_p50"] = pick("hinf_torque_share", "p50")
        row["saturated_steps"] = pick("saturated_steps")
        row["tau_limit_violations"] = pick("tau_limit_violations")
        row["degraded_steps"] = pick("degraded_steps")
        row["optimizer_solve_ms_p50"] = pick("optimizer_solve_ms", "p50")
        row["gamma_p50"] = pick("gamma", "p50")
        row["gains_updates"] = pick("gains_updates")
        row["deterministic"] = all(s.get("deterministic") is True for s in summ) if summ else None
        limits = tau_limits(runs[0][1]) if runs else None
        row["groups"] = []
        for gname, unit, idx in GROUPS:
            vals = []
            for s in summ:
                t = s.get("tau_max_abs")
                if isinstance(t, list) and len(t) == 12:
                    vals.append(max(abs(t[i]) for i in idx))
            lim = max(limits[i] for i in idx) if limits else None
            row["groups"].append({"group": gname, "unit": unit, "max_abs": stats(vals),
                                  "limit": lim})
        rows.append(row)
    return rows


def runs_table(rows):
    head = ["member", "runs", "ee RMS (mm)", "ee final (mm)", "ee max (mm)",
            "ee max after the first step (mm)"]
    for gname, unit, _ in GROUPS:
        head.append("peak %s (%s)" % (gname, unit))
    head += ["saturated steps", "eq. 39 violations", "solve p50 (ms)", "gamma p50",
             "H-inf torque share p50", "paper"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        cells = [r["label"], "%d/%d" % (r["runs"], r["attempted"]),
                 cell(r["ee_error_rms_m"], 1e3), cell(r["ee_error_final_m"], 1e3),
                 cell(r["ee_error_max_m"], 1e3), cell(r.get("ee_error_max_after_step_m"), 1e3)]
        for grp in r["groups"]:
            c = cell(grp["max_abs"], spread=False, digits=4)
            if grp["max_abs"] is not None:
                c += " (max %s) / %s" % (g(grp["max_abs"]["max"], 4), g(grp["limit"], 4))
            cells.append(c)
        cells += [cell(r["saturated_steps"], spread=False), cell(r["tau_limit_violations"], spread=False),
                  cell(r["optimizer_solve_ms_p50"], spread=False),
                  cell(r["gamma_p50"], spread=False), cell(r.get("hinf_share_p50"), spread=False),
                  r["paper"]]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def err_series(run_dir):
    """t, (ex, ey, ez) in mm from the run's plots/ee_error.csv; None if missing."""
    path = os.path.join(run_dir, "plots", "ee_error.csv")
    if not os.path.exists(path):
        return None
    header, cols = read_csv(path)
    unit = None
    for u, scale in (("mm", 1.0), ("m", 1e3)):
        if "err_x_%s" % u in cols:
            unit = (u, scale)
            break
    if unit is None or not cols.get("t_s"):
        return None
    u, scale = unit
    return cols["t_s"], [[x * scale for x in cols["err_%s_%s" % (a, u)]] for a in "xyz"]


def fig_errors(study, out):
    plt = out.plt
    fig, axes = plt.subplots(4, 1, figsize=(11, 11), sharex=True)
    rows = []
    any_data = False
    for k, m in enumerate(study["members"]):
        runs = member_runs(study, m)
        color = "C%d" % k
        norms = []
        for j, (seed, d, _) in enumerate(runs):
            s = err_series(d)
            if s is None:
                continue
            t, e = s
            any_data = True
            norm = [math.sqrt(a * a + b * b + c * c) for a, b, c in zip(*e)]
            norms.append((t, norm))
            for i in range(len(t)):
                rows.append([m["name"], seed, t[i], e[0][i], e[1][i], e[2][i], norm[i]])
            if j == 0:
                for i in range(3):
                    axes[i].plot(t, e[i], color=color, lw=1.1, label="%s (seed %s)" % (m["label"], seed))
        if norms:
            n = min(len(x[1]) for x in norms)
            t = norms[0][0][:n]
            lo = [min(x[1][i] for x in norms) for i in range(n)]
            hi = [max(x[1][i] for x in norms) for i in range(n)]
            med = [sorted(x[1][i] for x in norms)[len(norms) // 2] for i in range(n)]
            axes[3].plot(t, [max(v, 1e-12) for v in med], color=color, lw=1.1,
                         label="%s, median of %d seeds" % (m["label"], len(norms)))
            axes[3].fill_between(t, [max(v, 1e-12) for v in lo], [max(v, 1e-12) for v in hi],
                                 color=color, alpha=0.2, lw=0)
    for i, ax in enumerate(axes[:3]):
        ax.axhline(0.0, color="k", lw=0.6)
        ax.set_ylabel("%s error (mm)" % "XYZ"[i])
        ax.grid(True, alpha=0.4)
    axes[0].legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    axes[3].set_yscale("log")
    axes[3].set_ylabel("|e| (mm), log")
    axes[3].grid(True, alpha=0.4, which="both")
    axes[3].legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    axes[3].set_xlabel("simulated time (s)")
    fig.suptitle("%s (paper %s)\nend-effector error, end effector minus desired: (a-c) X, Y, Z of "
                 "each member's first seed; (d) |e|, median and min..max over the seeds"
                 % (study.get("title") or study["study"], study.get("figures", "")), fontsize=10)
    fig.tight_layout()
    if not any_data:
        axes[0].text(0.5, 0.5, "no data: no completed run with plots/ee_error.csv",
                     transform=axes[0].transAxes, ha="center")
    out.save(fig, "ee_error", ["member", "seed", "t_s", "err_x_mm", "err_y_mm", "err_z_mm",
                               "err_norm_mm"], rows)


def fig_paths(study, out):
    plt = out.plt
    members = study["members"]
    n = len(members)
    cols = 2 if n > 1 else 1
    nrows = (n + cols - 1) // cols
    fig = plt.figure(figsize=(6.5 * cols, 5.8 * nrows))
    rows = []
    for k, m in enumerate(members):
        ax = fig.add_subplot(nrows, cols, k + 1, projection="3d")
        runs = member_runs(study, m)
        path = os.path.join(runs[0][1], "plots", "ee_path_3d.csv") if runs else None
        if not path or not os.path.exists(path):
            ax.set_title("(%s) %s: no data" % ("abcdefghij"[k % 10], m["label"]))
            continue
        _, c = read_csv(path)
        p = [c["ee_x_m"], c["ee_y_m"], c["ee_z_m"]]
        d = [c["ee_d_x_m"], c["ee_d_y_m"], c["ee_d_z_m"]]
        ax.plot(*p, color="k", lw=1.2, label="end effector")
        ax.plot(*d, color="tab:green", lw=1.4, ls="--", label="desired")
        ax.scatter(d[0][-1], d[1][-1], d[2][-1], facecolors="none", edgecolors="tab:green",
                   marker="o", s=200, linewidths=2)
        allp = [x for x in p[0] + d[0] if math.isfinite(x)], \
            [x for x in p[1] + d[1] if math.isfinite(x)], [x for x in p[2] + d[2] if math.isfinite(x)]
        if all(allp):
            ctr = [(min(a) + max(a)) / 2 for a in allp]
            r = max(max(max(a) - min(a) for a in allp) / 2, 0.05) * 1.1
            ax.set_xlim(ctr[0] - r, ctr[0] + r)
            ax.set_ylim(ctr[1] - r, ctr[1] + r)
            ax.set_zlim(ctr[2] + r, ctr[2] - r)  # NED: down drawn downwards
        ax.set_xlabel("x North (m)")
        ax.set_ylabel("y East (m)")
        ax.set_zlabel("z Down (m)")
        ax.set_title("(%s) %s, seed %s" % ("abcdefghij"[k % 10], m["label"], runs[0][0]), fontsize=10)
        ax.legend(loc="upper left", fontsize=8)
        for i in range(len(p[0])):
            rows.append([m["name"], runs[0][0], c["t_s"][i], p[0][i], p[1][i], p[2][i],
                         d[0][i], d[1][i], d[2][i]])
    fig.suptitle("%s\nend-effector paths (black) against the desired path (green, dashed), NED"
                 % (study.get("title") or study["study"]), fontsize=11)
    fig.tight_layout()
    out.save(fig, "ee_path_3d", ["member", "seed", "t_s", "ee_x_m", "ee_y_m", "ee_z_m",
                                 "ee_d_x_m", "ee_d_y_m", "ee_d_z_m"], rows)


DETAIL = [("fig12_vehicle_velocity", "vehicle_velocity"), ("fig12_joint_velocity", "joint_velocity"),
          ("fig13_vehicle_acceleration", "vehicle_acceleration"),
          ("fig13_joint_acceleration", "joint_acceleration"),
          ("fig14_vehicle_forces", "vehicle_forces"), ("fig14_joint_torques", "joint_torques")]


def copy_detail(study, folder):
    name = study.get("detail_member")
    if not name:
        return []
    m = next((m for m in study["members"] if m["name"] == name), None)
    runs = member_runs(study, m) if m else []
    if not runs:
        return []
    copied = []
    for dst, src in DETAIL:
        for ext in (".png", ".csv"):
            p = os.path.join(runs[0][1], "plots", src + ext)
            if os.path.exists(p):
                shutil.copyfile(p, os.path.join(folder, dst + ext))
                if ext == ".png":
                    copied.append(dst + ".png")
    return copied


def compare_rows(study):
    cmp_dir = study.get("compare", {}).get("dir")
    path = os.path.join(cmp_dir, "compare.json") if cmp_dir else None
    if not path or not os.path.exists(path):
        return None, None
    c = load_json(path)
    recs = c.get("records", [])
    ref_gamma = {}
    for r in recs:
        if r["algorithm"] == "reference" and r.get("feasible") and r.get("gamma") is not None:
            ref_gamma[r["snapshot"]] = min(ref_gamma.get(r["snapshot"], float("inf")), r["gamma"])
    labels = {m["name"]: m for m in study["members"]}
    rows = []
    for algo in c.get("algorithms", []):
        mine = [r for r in recs if r["algorithm"] == algo]
        if not mine:
            continue

        def gratio(r):
            if not r.get("feasible") or r.get("gamma") is None or r["snapshot"] not in ref_gamma:
                return float("inf")
            return r["gamma"] / ref_gamma[r["snapshot"]]

        repeats = sorted({r["repeat"] for r in mine})
        per_rep_med = []
        for rep in repeats:
            v = sorted(gratio(r) for r in mine if r["repeat"] == rep)
            per_rep_med.append(v[len(v) // 2] if len(v) % 2 else 0.5 * (v[len(v) // 2 - 1] + v[len(v) // 2]))
        ms = sorted(r["ms"] for r in mine)
        evals = sorted(r["evals"] for r in mine)
        allr = [gratio(r) for r in mine]
        s = c.get("summary", {}).get(algo, {})
        m = labels.get(algo, {"label": algo, "paper": "(the yardstick)" if algo == "reference" else ""})
        rows.append({"name": algo, "label": m.get("label", algo), "paper": m.get("paper", ""),
                     "solves": len(mine), "repeats": len(repeats),
                     "ms_median": ms[len(ms) // 2], "evals_median": evals[len(evals) // 2],
                     "gamma_ratio_repeat_medians": stats(per_rep_med),
                     "gamma_ratio_best": min(allr), "gamma_ratio_worst": max(allr),
                     "cost_ratio_median": s.get("median_ratio"),
                     "feasible_fraction": s.get("feasible_fraction"),
                     "within_2pct_fraction": s.get("within_2pct_fraction"),
                     "gains_within_10pct_fraction": s.get("gains_within_10pct_fraction")})
    return rows, c


def compare_table(rows):
    head = ["algorithm", "solves", "time per solve, median (ms)", "evaluations, median",
            "gamma / gamma_ref (mean ± sd of the repeats' medians)", "best..worst",
            "cost ratio, median", "feasible", "within 2 % of reference",
            "p, v within 10 % of reference's (cost-setting DOFs)", "paper"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        lines.append("| " + " | ".join([
            r["label"], str(r["solves"]), g(r["ms_median"], 4), g(float(r["evals_median"]), 5),
            cell(r["gamma_ratio_repeat_medians"], spread=True, digits=4),
            "%s..%s" % (g(r["gamma_ratio_best"], 4), g(r["gamma_ratio_worst"], 4)),
            g(r["cost_ratio_median"], 4), g(r["feasible_fraction"], 3),
            g(r["within_2pct_fraction"], 3),
            "-" if r.get("gains_within_10pct_fraction") is None
            else g(r["gains_within_10pct_fraction"], 3), r["paper"]]) + " |")
    return "\n".join(lines)


def main():
    if len(sys.argv) != 2 or sys.argv[1] in ("-h", "--help"):
        print(__doc__)
        sys.exit(0 if len(sys.argv) == 2 else 2)
    try:
        study = load_json(sys.argv[1])
    except (OSError, ValueError) as e:
        fail("%s: %s" % (sys.argv[1], e), 2)
    root = os.path.dirname(os.path.abspath(sys.argv[1]))
    figures = os.path.join(root, "figures")
    try:
        out = Out(figures)
    except ImportError as e:
        fail("matplotlib is missing (%s): apt-get install python3-matplotlib" % e)
    mach = study.get("machine", {})
    cmd = study.get("command") or "uvms-compose study %s" % study.get("source_file", "?")
    md = ["# %s" % (study.get("title") or study["study"]), "",
          "Paper: %s. %s" % (study.get("figures", ""), study.get("paper", "")), "",
          "Made by `%s` (%s; %s, %s cores, %s); scenario `%s` (relative to the study file), seeds %s; "
          "study %s after %.0f s." % (
              cmd, study.get("started", "?"), mach.get("cpu", "?"), mach.get("nproc", "?"),
              mach.get("kernel", "?"), study.get("scenario_arg", study.get("scenario", "?")),
              ", ".join(str(s) for s in study.get("seeds", [])), study.get("state", "?"),
              study.get("wall_s", 0.0)), ""]
    result = {"study": study["study"], "kind": study["kind"], "dir": root}
    if study["kind"] == "runs":
        rows = runs_rows(study)
        result["members"] = rows
        fig_errors(study, out)
        fig_paths(study, out)
        detail = copy_detail(study, figures)
        table = runs_table(rows)
        md += [table, "",
               "Each cell: mean ± sample standard deviation (min..max) over the member's completed "
               "seeds; peak columns: mean over the seeds of each run's peak applied |tau| in the group (in "
               "brackets the largest) / the eq. 39 limit. From each run's `summary.json` (DIR/MEMBER/seed-S/). `saturated steps`: "
               "steps whose unsaturated command exceeded eq. 39 and was clipped; `eq. 39 "
               "violations`: commands that reached the plant outside the limits (must be 0). "
               "`solve p50`, `gamma p50`: the optimiser's median solve time and the controller's "
               "median gamma ('-': no optimiser in the loop); the gamma ratio to the best "
               "attainable value is Case 2's measurement.", ""]
        md += ["![end-effector error](figures/ee_error.png)", "",
               "![end-effector paths](figures/ee_path_3d.png)", ""]
        for f in detail:
            md += ["![%s](figures/%s)" % (f[:-4], f), ""]
        nondet = [r["name"] for r in rows if r["deterministic"] is False]
        md += ["Every completed run was deterministic (lockstep, no degraded step, no restart): "
               "re-running a member with the same seed gives the same numbers to the last bit."
               if not nondet else
               "Not deterministic (a degraded step, a restart or a realtime clock) in: " +
               ", ".join(nondet) + "; their numbers can differ between re-runs.", ""]
        bad = [(m["name"], r["seed"], r["rc"]) for m in study["members"] for r in m["runs"]
               if r.get("rc") != 0]
        if bad:
            md += ["Runs that did not complete (excluded from the table): " +
                   ", ".join("%s seed %s (exit %s)" % b for b in bad), ""]
        print(table)
    else:
        rows, c = compare_rows(study)
        if rows is None:
            md += ["No compare.json: the comparison did not complete (exit %s)." %
                   study.get("compare", {}).get("rc"), ""]
            result["members"] = []
        else:
            result["members"] = rows
            table = compare_table(rows)
            fig8 = os.path.join(study["compare"]["dir"], "fig8_compare.png")
            if os.path.exists(fig8):
                shutil.copyfile(fig8, os.path.join(figures, "fig8_compare.png"))
            md += [table, "",
                   "On %d snapshots of the grasp run (every %s s plus just before and after each "
                   "disturbance step), every algorithm cold, %s evaluations per solve, %d repeats "
                   "(seeds). gamma_ref: `reference`'s gamma on the same snapshot (per-DOF Riccati "
                   "table + bisection + CMA-ES starts). Time: wall milliseconds per solve on this "
                   "machine. From `compare/compare.json`." % (
                       len(c.get("snapshots", [])), g(c.get("collection", {}).get("snapshot_every_s")),
                       c.get("budget"), c.get("repeats", 1)), "",
                   "![Fig. 8](figures/fig8_compare.png)", ""]
            print(table)
    with open(os.path.join(root, "results.md"), "w") as f:
        f.write("\n".join(md))
    with open(os.path.join(root, "results.json"), "w") as f:
        json.dump(result, f, indent=1, default=str)
    print("%s: %s, %s" % (PROG, os.path.join(root, "results.md"), figures))


if __name__ == "__main__":
    main()
