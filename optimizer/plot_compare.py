#!/usr/bin/python3
"""Fig. 8 of the paper (Case 2) from `uvms-optimizer compare`'s compare.json.

Three panels: (a) best cost (log) against evaluations (log), median over the snapshots and
repeats, one line per algorithm; (b) the same against wall milliseconds; (c) each algorithm's
final cost as a ratio to `reference` on every snapshot (1 = reference, dashed: within 2 %).

usage: plot_compare.py COMPARE_JSON OUT_PNG
"""
import argparse
import json
import math
import sys

PROG = "plot_compare.py"

COLORS = {"wolf_pack": "C3", "gwo": "C0", "pso": "C1", "ga": "C2", "aco": "C4",
          "kleinman": "C5", "reference": "k"}
MARKERS = {"wolf_pack": "o", "gwo": "s", "pso": "^", "ga": "v", "aco": "D",
           "kleinman": "x", "reference": "+"}


def fail(msg, code=1):
    print("%s: %s" % (PROG, msg), file=sys.stderr)
    sys.exit(code)


def step_at(trace, xs, col):
    """Best cost of a step-function trace ([evals, best, ms] rows) at each x of xs (column col
    is the x axis); nan before the first point."""
    out, j, cur = [], 0, float("nan")
    for x in xs:
        while j < len(trace) and trace[j][col] <= x:
            if trace[j][1] is not None:
                cur = trace[j][1]
            j += 1
        out.append(cur)
    return out


def median(vals):
    v = sorted(x for x in vals if not math.isnan(x))
    if not v:
        return float("nan")
    h = len(v) // 2
    return v[h] if len(v) % 2 else 0.5 * (v[h - 1] + v[h])


def logspace(lo, hi, n):
    lo, hi = math.log10(lo), math.log10(hi)
    return [10 ** (lo + (hi - lo) * i / (n - 1)) for i in range(n)]


def main():
    ap = argparse.ArgumentParser(prog=PROG, description=__doc__.split("\n\n")[1].replace("\n", " "))
    ap.add_argument("compare_json", help="compare.json written by uvms-optimizer compare")
    ap.add_argument("out_png", help="PNG to write")
    a = ap.parse_args()
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except Exception as e:  # noqa: BLE001 - any import failure means no plot
        fail("matplotlib is not available for %s (%s)" % (sys.executable, e), 3)
    try:
        with open(a.compare_json) as f:
            j = json.load(f)
    except OSError as e:
        fail("%s: cannot read (%s)" % (a.compare_json, e.strerror))
    except ValueError as e:
        fail("%s: not JSON (%s)" % (a.compare_json, str(e).splitlines()[0]))
    try:
        records, snaps, order = j["records"], j["snapshots"], j["algorithms"]
        budget = int(j["budget"])
    except (KeyError, TypeError, ValueError):
        fail("%s: not a compare.json (needs records, snapshots, algorithms, budget)" % a.compare_json)
    if not records:
        fail("%s: no records" % a.compare_json)

    by_algo = {}
    for r in records:
        by_algo.setdefault(r["algorithm"], []).append(r)
    max_ms = max((p[2] for r in records for p in r["trace"]), default=1.0)
    min_ms = min((p[2] for r in records for p in r["trace"] if p[2] > 0), default=1e-3)
    grid_e = logspace(1, max(budget, 10), 300)
    grid_ms = logspace(max(min_ms, 1e-4), max(max_ms, 2 * min_ms), 300)

    from matplotlib.ticker import FuncFormatter, NullFormatter

    fig, ax = plt.subplots(1, 3, figsize=(17, 5.2))
    finals = {}
    span = max((s["t_s"] for s in snaps), default=1.0) or 1.0
    for n_algo, name in enumerate(order):
        rs = by_algo.get(name, [])
        if not rs:
            continue
        # Widths fall along the order so that coinciding curves stay visible under each other.
        style = dict(color=COLORS.get(name), lw=max(1.0, 4.0 - 0.5 * n_algo))
        if name == "reference":
            style.update(ls="--", lw=1.3)
        for k, (col, grid) in enumerate(((0, grid_e), (2, grid_ms))):
            per = [step_at(r["trace"], grid, col) for r in rs]
            med = [median([p[i] for p in per]) for i in range(len(grid))]
            ax[k].plot(grid, med, label=name, drawstyle="steps-post", **style)
            if k == 0:
                finals[name] = median([r["cost"] if r["cost"] is not None else float("nan")
                                       for r in rs])
        # A small per-algorithm shift keeps coinciding markers apart.
        shift = (n_algo - 0.5 * (len(order) - 1)) * 0.006 * span
        ts = [snaps[r["snapshot"]]["t_s"] + shift for r in rs]
        ratio = [r["ratio"] if r["ratio"] is not None else float("nan") for r in rs]
        ax[2].plot(ts, ratio, ls="none", marker=MARKERS.get(name, "o"), color=COLORS.get(name),
                   mfc="none", ms=6, label=name)

    n_solves = len(by_algo.get(order[0], []))
    ax[0].set_title("(a) best cost vs evaluations\n(median of %d solves: %d snapshots)"
                    % (n_solves, len(snaps)))
    ax[0].set_xlabel("evaluations of the cost function (-)")
    ax[1].set_title("(b) best cost vs wall time\n(median of the same solves)")
    ax[1].set_xlabel("wall time in the solve (ms)")
    for k in (0, 1):
        ax[k].set_xscale("log")
        ax[k].set_yscale("log")
        ax[k].set_ylabel("best cost (-): gamma^2 (direct) or max + eps sum (structured)")
        ax[k].grid(True, which="both", alpha=0.3)
    ax[0].axvline(budget, color="0.5", lw=0.8, ls=":")
    ax[2].axhline(1.0, color="k", lw=0.8)
    ax[2].axhline(1.02, color="k", lw=0.8, ls="--")
    for s in snaps:
        if s.get("kind", "").find("after_step") >= 0:
            ax[2].axvline(s["t_s"], color="0.8", lw=0.8, zorder=0)
    ratios = [r["ratio"] for r in records if r["ratio"] is not None and r["ratio"] > 0]
    if ratios and max(ratios) / min(ratios) > 20:
        ax[2].set_yscale("log")
        ax[2].yaxis.set_major_formatter(FuncFormatter(lambda y, _: "%g" % y))
        ax[2].yaxis.set_minor_formatter(NullFormatter())
    # Say which median curves coincide (equal final medians): they hide each other.
    groups = []  # [value, names], equal within 1e-6 relative
    for name, c in finals.items():
        if math.isnan(c):
            continue
        for g in groups:
            if abs(g[0] - c) <= 1e-6 * max(abs(g[0]), abs(c)):
                g[1].append(name)
                break
        else:
            groups.append([c, [name]])
    same = [" = ".join(g[1]) for g in groups if len(g[1]) > 1]
    if same:
        fig.text(0.01, 0.01, "coinciding curves in (a), (b): " + "; ".join(same), fontsize=9,
                 va="bottom")
    ax[2].set_title("(c) final cost / reference per snapshot\n(grey: just after a disturbance step)")
    ax[2].set_xlabel("snapshot sim time t (s)")
    ax[2].set_ylabel("cost / reference cost (-)")
    ax[2].grid(True, which="both", alpha=0.3)
    ax[0].legend(fontsize=8, loc="best")
    fig.suptitle("Case 2 (Fig. 8): %s, law %s, budget %d evaluations per solve, cold starts"
                 % (j.get("scenario", "?"), j.get("law", "?"), budget))
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    try:
        fig.savefig(a.out_png, dpi=110)
    except OSError as e:
        fail("%s: cannot write (%s)" % (a.out_png, e.strerror))
    print("wrote " + a.out_png)


if __name__ == "__main__":
    main()
