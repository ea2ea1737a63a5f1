#!/usr/bin/python3
"""The paper's per-run figures (Figs. 7, 10-14, plus the NDO and the optimiser's gains) from the
CSV files `uvms-bag export RUN.db --csv DIR` writes (one file per topic).

Writes into OUT_DIR, each PNG with NAME.csv beside it holding exactly the data drawn (decimated
to at most --max-points rows per line; the columns state_seq and decim_step say which states):
  ee_error.png              end-effector position minus the desired path point (Figs. 7, 10)
  ee_path_3d.png            end-effector path against the desired one, NED axes (Fig. 11)
  vehicle_velocity.png      dq of the vehicle: NED rates (m/s), Euler-angle rates (rad/s) (Fig. 12)
  joint_velocity.png        dq of the 6 joints (rad/s) (Fig. 12)
  vehicle_acceleration.png  ddq of the vehicle (m/s^2, rad/s^2) (Fig. 13)
  joint_acceleration.png    ddq of the joints (rad/s^2) (Fig. 13)
  vehicle_forces.png        tau_applied body forces (N) and moments (N m), eq. 39 limits (Fig. 14)
  joint_torques.png         tau_applied joint torques (N m), eq. 39 limits (Fig. 14)
  disturbance_estimate.png  lumped disturbance (truth) against the NDO estimate, all 12 DOFs
  gains.png                 gamma of every gains message, the gains p, v, lambda in use and
                            each message's cost against its seed_cost
  gains_k.png               per group (vehicle, joints) the gains in use p, v and the H-infinity
                            K = W X^-1 (K_e, K_de), beside the eq. 39 torque margin
                            min_i 1 - |tau_applied_i| / tau_max_i

The time axis is the state's simulated time t_ns / 1e9; the other topics are joined to the
state by state_seq. Only uvms_state.csv is required: a missing optional topic (reference,
command, estimate, truth, gains) gives its figure a "no data" note. Exit status: 0 all figures
written from the data, 1 a figure could not use a file (e.g. a column is missing; the reason is
printed), 2 bad usage or no uvms_state.csv.

usage: plots.py CSV_DIR OUT_DIR [--vehicle ID] [--max-points N]
"""
import argparse
import csv
import math
import os
import sys
import warnings

PROG = "plots.py"

# eq. 39: |tau_1..3| <= 2000 N, |tau_4..6| <= 2000 N m, |tau_7..12| <= 500 N m.
FORCE_LIMIT_N = 2000.0
MOMENT_LIMIT_NM = 2000.0
JOINT_LIMIT_NM = 500.0

DOF_KEYS = ["x", "y", "z", "roll", "pitch", "yaw", "j1", "j2", "j3", "j4", "j5", "j6"]
VEHICLE_POS_LABELS = ["x (North)", "y (East)", "z (Down)"]
VEHICLE_ANG_LABELS = ["roll", "pitch", "yaw"]
JOINT_LABELS = ["joint %d" % (i + 1) for i in range(6)]
WRENCH_LABELS = ["X (surge force)", "Y (sway force)", "Z (heave force)",
                 "K (roll moment)", "M (pitch moment)", "N (yaw moment)"]
# Disturbances and their estimate are in q coordinates (NED forces, Euler-angle torques, joints).
Q_FORCE_LABELS = ["x (North)", "y (East)", "z (Down)", "roll", "pitch", "yaw"] + JOINT_LABELS
Q_FORCE_UNITS = ["N"] * 3 + ["N m"] * 9


class DataError(Exception):
    """A file is there but cannot be used (missing column, unparsable values)."""


def note(msg):
    print("%s: %s" % (PROG, msg), file=sys.stderr)


# ----------------------------------------------------------------------------------------------
# Reading the exported CSV files


class Topic:
    """One exported topic file: the header is read at once, columns only on demand."""

    def __init__(self, path):
        self.path = path
        self.name = os.path.basename(path)
        self.columns = []
        self.header_line = 0  # 0-based line index of the header
        with open(path, newline="") as f:
            for i, line in enumerate(f):
                if line.strip() == "" or line.lstrip().startswith("#"):
                    continue
                self.columns = [c.strip() for c in next(csv.reader([line]))]
                self.header_line = i
                break
        self.index = {c: i for i, c in enumerate(self.columns)}

    def resolve(self, name):
        """Column index of name ("q[3]", "t_ns"), tolerating a prefix ("state.q[3]") and the
        array forms name_3 / name.3; None if absent."""
        if name in self.index:
            return self.index[name]
        base, idx = name, None
        if name.endswith("]") and "[" in name:
            base, idx = name[:-1].split("[", 1)
        forms = [name]
        if idx is not None:
            forms += ["%s_%s" % (base, idx), "%s.%s" % (base, idx), "%s(%s)" % (base, idx)]
        for form in forms:
            if form in self.index:
                return self.index[form]
        for form in forms:
            hits = [i for c, i in self.index.items()
                    if c.endswith("." + form) or c.endswith("/" + form) or c.endswith(":" + form)]
            if len(hits) == 1:
                return hits[0]
        return None

    def has(self, name):
        return self.resolve(name) is not None

    def load(self, names):
        """{name: float array} of the named columns; raises DataError naming a missing one."""
        idx = []
        for n in names:
            i = self.resolve(n)
            if i is None:
                shown = ", ".join(self.columns[:12]) + (", ..." if len(self.columns) > 12 else "")
                raise DataError("%s has no column '%s' (its columns: %s)" % (self.name, n, shown))
            idx.append(i)
        data = self._read(idx)
        return {n: data[:, k] for k, n in enumerate(names)}

    def _read(self, idx):
        import numpy as np
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # "input contained no data" on header-only files
                a = np.loadtxt(self.path, delimiter=",", skiprows=self.header_line + 1,
                               usecols=idx, comments="#", quotechar='"', ndmin=2, dtype=float)
            if a.size == 0:
                return np.zeros((0, len(idx)))
            return a
        except ValueError:
            pass  # booleans, enum names, ragged rows: the slow, tolerant path
        rows = []
        with open(self.path, newline="") as f:
            for _ in range(self.header_line + 1):
                next(f)
            for rec in csv.reader(f):
                if not rec or rec[0].lstrip().startswith("#"):
                    continue
                rows.append([_number(rec[i]) if i < len(rec) else math.nan for i in idx])
        if not rows:
            return np.zeros((0, len(idx)))
        return np.array(rows, dtype=float)


def _number(text):
    t = text.strip().strip('"')
    if t == "true":
        return 1.0
    if t == "false":
        return 0.0
    try:
        return float(t)
    except ValueError:
        return math.nan


def open_topic(csv_dir, short):
    path = os.path.join(csv_dir, "uvms_%s.csv" % short)
    if not os.path.isfile(path):
        return None
    return Topic(path)


def arr(name, n):
    return ["%s[%d]" % (name, i) for i in range(n)]


def load_topic(topic, names, vehicle):
    """Loads names (+ vehicle when present) and keeps the rows of that vehicle."""
    want = list(names)
    has_vehicle = vehicle is not None and topic.has("vehicle")
    if has_vehicle and "vehicle" not in want:
        want.append("vehicle")
    d = topic.load(want)
    if has_vehicle:
        keep = d["vehicle"] == vehicle
        d = {k: v[keep] for k, v in d.items()}
    n = len(next(iter(d.values()))) if d else 0
    return d, n


def unique_last(seq):
    """Sorted unique seq values and the index of the last row holding each."""
    import numpy as np
    rev = seq[::-1]
    u, first_in_rev = np.unique(rev, return_index=True)
    return u, len(seq) - 1 - first_in_rev


def align(master_seq, other_seq, values):
    """values (rows of other_seq) at each master_seq; nan where the other has no such seq."""
    import numpy as np
    out = np.full((len(master_seq),) + values.shape[1:], np.nan)
    if len(other_seq) == 0:
        return out
    u, last = unique_last(other_seq)
    pos = np.searchsorted(u, master_seq)
    pos_c = np.clip(pos, 0, len(u) - 1)
    hit = u[pos_c] == master_seq
    out[hit] = values[last[pos_c[hit]]]
    return out


def decimation(n, max_points):
    """Row indices to draw (every step-th row, the last one always) and the step."""
    import numpy as np
    if n == 0:
        return np.zeros(0, dtype=int), 1
    step = max(1, int(math.ceil(n / float(max_points))))
    idx = np.arange(0, n, step)
    if idx[-1] != n - 1:
        idx = np.append(idx, n - 1)
    return idx, step


def _cell(v):
    """Shortest text that reads back to the same double; integers without a decimal point."""
    if v != v:
        return "nan"
    if v.is_integer() and abs(v) < 1e15:
        return "%d" % v
    return repr(v)


def write_csv(path, header, columns):
    import numpy as np
    with open(path, "w") as f:
        f.write(",".join(header) + "\n")
        if columns and len(columns[0]):
            data = np.column_stack(columns).astype(float).tolist()
            f.write("".join(",".join(map(_cell, row)) + "\n" for row in data))


# ----------------------------------------------------------------------------------------------
# Figure helpers


class Out:
    def __init__(self, out_dir, plt):
        self.dir = out_dir
        self.plt = plt
        self.problems = 0

    def save(self, fig, name, header, columns, what):
        png = os.path.join(self.dir, name + ".png")
        fig.savefig(png, dpi=110)
        self.plt.close(fig)
        write_csv(os.path.join(self.dir, name + ".csv"), header, columns)
        print("wrote %s (%s)" % (png, what))


def no_data(plt, title, text, figsize=(9, 5)):
    fig, ax = plt.subplots(figsize=figsize)
    ax.set_title(title)
    ax.text(0.5, 0.5, text, ha="center", va="center", transform=ax.transAxes, fontsize=13,
            wrap=True, color="0.25")
    ax.set_xticks([])
    ax.set_yticks([])
    fig.tight_layout()
    return fig


def decim_text(step, n):
    return "all %d states drawn" % n if step == 1 else \
        "decimated: 1 in %d of %d states drawn" % (step, n)


def footnote(fig, text):
    fig.text(0.005, 0.005, text, ha="left", va="bottom", fontsize=7, color="0.4")


class Run:
    """The state table (master time axis) and the optional topics of one recording."""

    def __init__(self, csv_dir, vehicle, max_points):
        self.csv_dir = csv_dir
        self.max_points = max_points
        self.state_topic = open_topic(csv_dir, "state")
        st = self.state_topic
        for need in ("seq", "t_ns"):
            if not st.has(need):
                raise DataError("%s has no column '%s'" % (st.name, need))
        if vehicle is None and st.has("vehicle"):
            v = st.load(["vehicle"])["vehicle"]
            vehicle = float(v[0]) if len(v) else None
        self.vehicle = vehicle
        base, _ = load_topic(st, ["seq", "t_ns"], vehicle)
        seq = base["seq"]
        # One row per state seq (the last received), in seq order.
        u, last = unique_last(seq)
        self.rows = last
        self.seq = u
        self.t = base["t_ns"][last] * 1e-9
        self.n = len(u)
        self.draw, self.step = decimation(self.n, max_points)
        self._state = {}
        # Every state column a figure draws, in one pass over the file.
        want = arr("ee_pose", 3) + arr("dq", 12) + arr("ddq", 12) + arr("tau_applied", 12)
        present = [c for c in want if st.has(c)]
        if present:
            self.state(present)

    def state(self, names):
        """State columns (one row per state seq); raises DataError naming a missing one."""
        need = [n for n in names if n not in self._state]
        if need:
            d, _ = load_topic(self.state_topic, need, self.vehicle)
            for k in need:
                self._state[k] = d[k][self.rows]
        return {k: self._state[k] for k in names}

    def joined(self, short, names):
        """Columns of topic short aligned to the state rows by state_seq (nan where missing);
        None if the file is absent or has no rows for this vehicle."""
        import numpy as np
        topic = open_topic(self.csv_dir, short)
        if topic is None:
            return None, "no uvms_%s.csv in this recording" % short
        key = "state_seq" if topic.has("state_seq") else "seq"
        d, n = load_topic(topic, [key] + names, self.vehicle)
        if n == 0:
            return None, "uvms_%s.csv has no samples" % short
        vals = np.column_stack([d[k] for k in names])
        aligned = align(self.seq, d[key], vals)
        return {k: aligned[:, i] for i, k in enumerate(names)}, None

    def time_of_seq(self, seq):
        """Simulated time (s) of state seq values: from the state table, else extrapolated."""
        import numpy as np
        if self.n == 0:
            return seq * 1e-3
        if self.n >= 2:
            dt = float(np.median(np.diff(self.t) / np.diff(self.seq)))
        else:
            dt = 1e-3
        t = self.t[0] + (seq - self.seq[0]) * dt
        pos = np.clip(np.searchsorted(self.seq, seq), 0, self.n - 1)
        hit = self.seq[pos] == seq
        t[hit] = self.t[pos[hit]]
        return t


# ----------------------------------------------------------------------------------------------
# The figures


def fig_ee_error(run, out):
    import numpy as np
    plt = out.plt
    name, title = "ee_error", "End-effector tracking error (end effector minus desired path point)"
    ee = run.state(arr("ee_pose", 3))
    ref, why = run.joined("reference", arr("ee_d", 3))
    if ref is None:
        fig = no_data(plt, title, "no data: " + why)
        out.save(fig, name, ["state_seq", "t_s", "err_x_m", "err_y_m", "err_z_m", "decim_step"],
                 [], "no data: " + why)
        return
    err = np.column_stack([ee["ee_pose[%d]" % i] - ref["ee_d[%d]" % i] for i in range(3)])
    ok = np.all(np.isfinite(err), axis=1)
    seq, t, err = run.seq[ok], run.t[ok], err[ok]
    idx, step = decimation(len(t), run.max_points)
    peak = float(np.nanmax(np.abs(err))) if len(err) else 0.0
    scale, unit = (1e3, "mm") if peak < 0.1 else (1.0, "m")
    e = err[idx] * scale
    fig, axes = plt.subplots(3, 1, figsize=(11, 8), sharex=True)
    for i, ax in enumerate(axes):
        ax.plot(t[idx], e[:, i], color="C%d" % i, lw=1.2, label="ee - desired, %s" % "XYZ"[i])
        ax.axhline(0.0, color="k", lw=0.6)
        ax.set_ylabel("%s error (%s)" % ("XYZ"[i], unit))
        ax.grid(True, alpha=0.4)
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=9)
    if len(err):
        norm = np.linalg.norm(err, axis=1)
        stats = "|e| rms %.3g %s, max %.3g %s, final %.3g %s" % (
            math.sqrt(float(np.mean(norm ** 2))) * scale, unit, float(norm.max()) * scale, unit,
            float(norm[-1]) * scale, unit)
    else:
        stats = "no state with a matching reference"
    axes[0].set_title("%s\n%s" % (title, stats))
    axes[-1].set_xlabel("simulated time (s)")
    footnote(fig, "state ee_pose[0..2] - reference ee_d[0..2], NED; " + decim_text(step, len(t)))
    fig.tight_layout()
    header = ["state_seq", "t_s"] + ["err_%s_%s" % (a, unit) for a in "xyz"] + ["decim_step"]
    cols = [seq[idx], t[idx]] + [e[:, i] for i in range(3)] + [np.full(len(idx), step)]
    out.save(fig, name, header, cols, "%d points, unit %s" % (len(idx), unit))


def set_equal_3d(ax, pts):
    import numpy as np
    p = pts[np.all(np.isfinite(pts), axis=1)]
    if len(p) == 0:
        return
    lo, hi = p.min(axis=0), p.max(axis=0)
    c, r = (lo + hi) / 2, max(float((hi - lo).max()) / 2, 0.05) * 1.1
    ax.set_xlim(c[0] - r, c[0] + r)
    ax.set_ylim(c[1] - r, c[1] + r)
    ax.set_zlim(c[2] + r, c[2] - r)  # NED: down is positive, drawn downwards
    try:
        ax.set_box_aspect((1, 1, 1))
    except AttributeError:
        pass


def fig_ee_path(run, out):
    import numpy as np
    plt = out.plt
    name = "ee_path_3d"
    title = "End-effector path (black) against the desired path (green), NED"
    ee = run.state(arr("ee_pose", 3))
    ref, why = run.joined("reference", arr("ee_d", 3))
    p = np.column_stack([ee["ee_pose[%d]" % i] for i in range(3)])
    d = (np.column_stack([ref["ee_d[%d]" % i] for i in range(3)]) if ref is not None
         else np.full_like(p, np.nan))
    idx, step = run.draw, run.step
    p, d = p[idx], d[idx]
    fig = plt.figure(figsize=(9, 8))
    ax = fig.add_subplot(111, projection="3d")
    ax.plot(p[:, 0], p[:, 1], p[:, 2], color="k", lw=1.6, label="end effector (state ee_pose)")
    dok = np.all(np.isfinite(d), axis=1)
    if dok.any():
        dd = d[dok]
        ax.plot(dd[:, 0], dd[:, 1], dd[:, 2], color="tab:green", lw=1.6, ls="--",
                label="desired (reference ee_d)")
        ax.scatter(*dd[-1], facecolors="none", edgecolors="tab:green", marker="o", s=260,
                   linewidths=2, label="desired end")
    if len(p):
        ax.scatter(*p[0], color="tab:blue", marker="^", s=70, label="start")
        ax.scatter(*p[-1], color="tab:red", marker="s", s=50, label="end")
    ax.set_xlabel("x North (m)")
    ax.set_ylabel("y East (m)")
    ax.set_zlabel("z Down (m)")
    set_equal_3d(ax, np.vstack([p, d]))
    ax.legend(loc="upper left", fontsize=9)
    ax.set_title(title if ref is not None else title + "\n(no desired path: %s)" % why)
    footnote(fig, decim_text(step, run.n))
    fig.tight_layout()
    header = ["state_seq", "t_s", "ee_x_m", "ee_y_m", "ee_z_m",
              "ee_d_x_m", "ee_d_y_m", "ee_d_z_m", "decim_step"]
    cols = [run.seq[idx], run.t[idx]] + [p[:, i] for i in range(3)] + \
        [d[:, i] for i in range(3)] + [np.full(len(idx), step)]
    out.save(fig, name, header, cols, "%d points" % len(idx))


def panels(run, out, name, title, member, groups, footer, limits=None):
    """Time-series panels of state member: groups = [(dof indices, labels, ylabel, csv unit,
    limit or None)]."""
    import numpy as np
    plt = out.plt
    dofs = [i for g in groups for i in g[0]]
    d = run.state(["%s[%d]" % (member, i) for i in dofs])
    idx, step = run.draw, run.step
    t = run.t[idx]
    fig, axes = plt.subplots(len(groups), 1, figsize=(11, 3.6 * len(groups) + 0.6), sharex=True,
                             squeeze=False)
    header, cols = ["state_seq", "t_s"], [run.seq[idx], t]
    limit_cols = []
    for ax, (ids, labels, ylabel, unit, limit) in zip(axes[:, 0], groups):
        for k, (i, lab) in enumerate(zip(ids, labels)):
            y = d["%s[%d]" % (member, i)][idx]
            ax.plot(t, y, color="C%d" % k, lw=1.1, label=lab)
            header.append("%s_%s_%s" % (member, DOF_KEYS[i], unit))
            cols.append(y)
        if limit is not None:
            ax.axhline(limit, color="r", ls="--", lw=1.2, label="eq. 39 limit +-%g" % limit)
            ax.axhline(-limit, color="r", ls="--", lw=1.2)
            lab = "limit_%s" % unit
            if lab not in [h for h, _ in limit_cols]:
                limit_cols.append((lab, limit))
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.4)
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=9)
    axes[0, 0].set_title(title)
    axes[-1, 0].set_xlabel("simulated time (s)")
    footnote(fig, "%s; %s" % (footer, decim_text(step, run.n)))
    fig.tight_layout()
    for lab, lim in limit_cols:
        header.append(lab)
        cols.append(np.full(len(idx), lim))
    header.append("decim_step")
    cols.append(np.full(len(idx), step))
    out.save(fig, name, header, cols, "%d points" % len(idx))


def fig_kinematics(run, out):
    v3, a3, j6 = [0, 1, 2], [3, 4, 5], list(range(6, 12))
    panels(run, out, "vehicle_velocity", "Vehicle velocities (state dq)", "dq",
           [(v3, VEHICLE_POS_LABELS, "NED velocity (m/s)", "m_per_s", None),
            (a3, VEHICLE_ANG_LABELS, "Euler-angle rate (rad/s)", "rad_per_s", None)],
           "state dq[0..5]: d/dt of NED position and roll, pitch, yaw")
    panels(run, out, "joint_velocity", "Joint velocities (state dq)", "dq",
           [(j6, JOINT_LABELS, "joint velocity (rad/s)", "rad_per_s", None)], "state dq[6..11]")
    panels(run, out, "vehicle_acceleration", "Vehicle accelerations (state ddq)", "ddq",
           [(v3, VEHICLE_POS_LABELS, "NED acceleration (m/s$^2$)", "m_per_s2", None),
            (a3, VEHICLE_ANG_LABELS, "Euler-angle acceleration (rad/s$^2$)", "rad_per_s2", None)],
           "state ddq[0..5]: over the plant step that ended at t")
    panels(run, out, "joint_acceleration", "Joint accelerations (state ddq)", "ddq",
           [(j6, JOINT_LABELS, "joint acceleration (rad/s$^2$)", "rad_per_s2", None)],
           "state ddq[6..11]")
    panels(run, out, "vehicle_forces", "Vehicle generalized forces applied (state tau_applied)",
           "tau_applied",
           [(v3, WRENCH_LABELS[:3], "body force (N)", "N", FORCE_LIMIT_N),
            (a3, WRENCH_LABELS[3:], "body moment (N m)", "N_m", MOMENT_LIMIT_NM)],
           "tau_applied[0..5]: body-frame wrench after saturation; dashed: eq. 39")
    panels(run, out, "joint_torques", "Joint torques applied (state tau_applied)", "tau_applied",
           [(j6, JOINT_LABELS, "joint torque (N m)", "N_m", JOINT_LIMIT_NM)],
           "tau_applied[6..11] after saturation; dashed: eq. 39")


def fig_disturbance(run, out):
    import numpy as np
    plt = out.plt
    name = "disturbance_estimate"
    title = "Lumped disturbance (truth tau_lumped) and NDO estimate (estimate tau_c), all 12 DOFs"
    header = ["state_seq", "t_s"] + \
        ["lumped_%s_%s" % (k, u.replace(" ", "_")) for k, u in zip(DOF_KEYS, Q_FORCE_UNITS)] + \
        ["estimate_%s_%s" % (k, u.replace(" ", "_")) for k, u in zip(DOF_KEYS, Q_FORCE_UNITS)] + \
        ["decim_step"]
    truth, why_t = run.joined("truth", arr("tau_lumped", 12))
    est, why_e = run.joined("estimate", arr("tau_c", 12))
    if truth is None and est is None:
        why = "no data: %s; %s" % (why_t, why_e)
        out.save(no_data(plt, title, why), name, header, [], why)
        return
    nanm = np.full((run.n, 12), np.nan)
    lt = np.column_stack([truth["tau_lumped[%d]" % i] for i in range(12)]) if truth else nanm
    le = np.column_stack([est["tau_c[%d]" % i] for i in range(12)]) if est else nanm
    ok = np.any(np.isfinite(lt), axis=1) | np.any(np.isfinite(le), axis=1)
    seq, t, lt, le = run.seq[ok], run.t[ok], lt[ok], le[ok]
    idx, step = decimation(len(t), run.max_points)
    seq, t, lt, le = seq[idx], t[idx], lt[idx], le[idx]
    fig, axes = plt.subplots(4, 3, figsize=(14, 11), sharex=True)
    for i in range(12):
        ax = axes[i // 3, i % 3]
        m = np.isfinite(lt[:, i])
        ax.plot(t[m], lt[m, i], color="k", lw=1.3, label="lumped disturbance (truth)")
        m = np.isfinite(le[:, i])
        ax.plot(t[m], le[m, i], color="tab:red", lw=1.0, ls="--", label="NDO estimate tau_c")
        ax.set_title(Q_FORCE_LABELS[i], fontsize=10)
        ax.set_ylabel(Q_FORCE_UNITS[i])
        ax.grid(True, alpha=0.4)
        if i // 3 == 3:
            ax.set_xlabel("simulated time (s)")
    missing = []
    if truth is None:
        missing.append("truth: " + why_t)
    if est is None:
        missing.append("estimate: " + why_e)
    sub = "q coordinates (NED forces, Euler-angle and joint torques)"
    if missing:
        sub += "; no data for " + "; ".join(missing)
    fig.suptitle("%s\n%s" % (title, sub), fontsize=12)
    h, lab = axes[0, 0].get_legend_handles_labels()
    fig.legend(h, lab, loc="upper right", fontsize=9)
    footnote(fig, decim_text(step, int(ok.sum())))
    fig.tight_layout(rect=(0, 0.01, 1, 0.95))
    cols = [seq, t] + [lt[:, i] for i in range(12)] + [le[:, i] for i in range(12)] + \
        [np.full(len(idx), step)]
    out.save(fig, name, header, cols, "%d points%s" % (len(idx), " (partial)" if missing else ""))


def load_gains(run, names):
    """uvms_gains.csv of this vehicle in snapshot-time order: (g, rows, t). g holds seq,
    state_seq, t_ns, names, instance (0 if the file has none) and whichever of feasible, cost,
    seed_cost the file has (older recordings lack seed_cost); rows is 0 if there is no message."""
    import numpy as np
    topic = open_topic(run.csv_dir, "gains")
    if topic is None or not len(topic.columns):
        return None, 0, None
    optional = [n for n in ("instance", "feasible", "cost", "seed_cost") if topic.has(n)]
    g, rows = load_topic(topic, ["seq", "state_seq", "t_ns"] + names + optional, run.vehicle)
    if rows == 0:
        return None, 0, None
    if "instance" not in g:
        g["instance"] = np.zeros(rows)
    # The snapshot's simulated time; state_seq through the state table where t_ns is unset.
    t = g["t_ns"] * 1e-9
    unset = ~(g["t_ns"] > 0)
    if unset.any():
        t[unset] = run.time_of_seq(g["state_seq"][unset])
    order = np.argsort(t, kind="stable")
    return {k: v[order] for k, v in g.items()}, rows, t[order]


class InUse:
    """Which gains messages the controller used, from the command's (gains_instance, gains_seq).
    Per message: first and last state time in use (t_use, t_use_end; nan: never). Per state:
    at_state, the message row in use (-1 unknown, -2 the scenario's defaults). defaults_until:
    end of the last stretch on defaults (None: none). note: why in-use is unknown ("" if known);
    without a command the gains at a state are the latest message by snapshot time."""

    def __init__(self, run, g, rows, t):
        import numpy as np
        inst = g["instance"]
        self.t_use = np.full(rows, np.nan)
        self.t_use_end = np.full(rows, np.nan)
        self.at_state = np.full(run.n, -1, dtype=int)
        self.defaults_until = None
        self.note = ""
        cmd, why = None, "no uvms_command.csv"
        cmd_topic = open_topic(run.csv_dir, "command")
        if cmd_topic is not None:
            cnames = ["gains_seq"] + (["gains_instance"] if cmd_topic.has("gains_instance")
                                      else [])
            cmd, why = run.joined("command", cnames)
        if cmd is None:
            self.note = "in use unknown (%s): gains drawn from their snapshot time" % why
            self.at_state = np.searchsorted(t, run.t, side="right") - 1
            return
        cseq = cmd["gains_seq"]
        cinst = cmd.get("gains_instance", np.zeros(run.n))
        have = np.flatnonzero(np.isfinite(cseq))
        lookup = {}
        for r in range(rows):
            lookup[(inst[r], g["seq"][r])] = r  # the last message of that (instance, seq)
        tt, cs, ci = run.t[have], cseq[have], cinst[have]
        row_have = np.full(len(have), -1, dtype=int)
        if len(tt):
            change = np.flatnonzero(np.r_[True, (np.diff(cs) != 0) | (np.diff(ci) != 0)])
            ends = np.r_[change[1:] - 1, len(tt) - 1]
            for a, b in zip(change, ends):
                if cs[a] == 0:
                    row_have[a:b + 1] = -2
                    self.defaults_until = tt[b] if self.defaults_until is None else max(
                        self.defaults_until, tt[b])
                    continue
                r = lookup.get((ci[a], cs[a]))
                if r is None:
                    continue
                row_have[a:b + 1] = r
                if not np.isfinite(self.t_use[r]):
                    self.t_use[r] = tt[a]
                self.t_use_end[r] = tt[b]
            # A state the controller did not answer keeps the gains of the one before it.
            last = np.full(run.n, -1, dtype=int)
            last[have] = np.arange(len(have))
            last = np.maximum.accumulate(last)
            self.at_state = np.where(last >= 0, row_have[np.maximum(last, 0)], -1)
        if not np.isfinite(self.t_use).any():
            self.note = "the controller used none of these gains (command gains_seq)"


def feedback_gains(g):
    """K_i = W_i X_i^-1 of every message as the controller derives it (derive_feedback in
    controller/laws.cpp; u_i = K_e e_i + K_de de_i, e = q - q_d): (K_e, K_de), rows x 12; nan
    where X_i is not positive definite (the controller rejects such gains)."""
    import numpy as np
    x11, x12, x22, w1, w2 = [np.column_stack([g["%s[%d]" % (m, i)] for i in range(12)])
                             for m in ("x11", "x12", "x22", "w1", "w2")]
    det = x11 * x22 - x12 * x12
    bad = ~((x11 > 0) & (det > 0))
    with np.errstate(divide="ignore", invalid="ignore"):
        k_e = (w1 * x22 - w2 * x12) / det
        k_de = (w2 * x11 - w1 * x12) / det
    k_e[bad] = np.nan
    k_de[bad] = np.nan
    return k_e, k_de


def fig_gains(run, out):
    import numpy as np
    plt = out.plt
    name = "gains"
    title = "Optimiser gains: gamma of every solution and the CTC / NDO gains in use"
    keys = ["t_s", "instance", "seq", "state_seq", "feasible", "gamma", "cost", "seed_cost",
            "t_in_use_s", "t_in_use_end_s"]
    header = keys + ["p_%s_per_s2" % k for k in DOF_KEYS] + \
        ["v_%s_per_s" % k for k in DOF_KEYS] + ["lambda_%s_per_s" % k for k in DOF_KEYS] + \
        ["decim_step"]
    g, rows, t = load_gains(run, ["gamma"] + arr("p", 12) + arr("v", 12) + arr("lambda", 12))
    if rows == 0:
        text = "no optimiser gains in this recording"
        out.save(no_data(plt, title, text), name, header, [], text)
        return
    inst = g["instance"]
    feas = g["feasible"] if "feasible" in g else np.full(rows, np.nan)
    cost = g["cost"] if "cost" in g else np.full(rows, np.nan)
    seed = g["seed_cost"] if "seed_cost" in g else np.full(rows, np.nan)
    use = InUse(run, g, rows, t)
    t_use, t_use_end, use_note, defaults_until = \
        use.t_use, use.t_use_end, use.note, use.defaults_until
    used = np.isfinite(t_use)
    run_dt = float(np.median(np.diff(run.t))) if run.n > 1 else 1e-3
    fig, axes = plt.subplots(5, 1, figsize=(11, 16), sharex=True)
    ax = axes[0]
    instances = np.unique(inst)
    for k, i in enumerate(instances):
        m = inst == i
        ax.plot(t[m], g["gamma"][m], ls="none", marker="o", ms=4, color="C%d" % (k % 10),
                label="instance %d solutions" % i)
        bad = m & (feas == 0)
        if bad.any():
            ax.plot(t[bad], g["gamma"][bad], ls="none", marker="x", ms=7, color="r")
    if (feas == 0).any():
        ax.plot([], [], ls="none", marker="x", color="r", label="infeasible")

    def steps(values, ax, label, color, lw=1.4):
        """Step line of the gains in use (or of every message if in-use is unknown)."""
        if used.any():
            r = np.flatnonzero(used)
            r = r[np.argsort(t_use[r])]
            xs = np.ravel(np.column_stack([t_use[r], t_use_end[r]]))
            ys = np.repeat(values[r], 2)
            # Break the line where the next gains do not follow on (defaults, unknown gains).
            gap = np.flatnonzero(t_use[r][1:] - t_use_end[r][:-1] > 1.5 * run_dt) + 1
            xs = np.insert(xs, 2 * gap, np.nan)
            ys = np.insert(ys, 2 * gap, np.nan)
            ax.plot(xs, ys, color=color, lw=lw, label=label)
        else:
            end = run.t[-1] if run.n else t[-1]
            ax.step(np.r_[t, max(end, t[-1])], np.r_[values, values[-1]], where="post",
                    color=color, lw=lw, label=label)

    steps(g["gamma"], ax, "gamma in use" if used.any() else "gamma", "k")
    ax.set_ylabel("gamma (L2 gain bound, -)")
    ax.set_title("%s%s" % (title, "\n" + use_note if use_note else ""))
    for r, (member, ylabel) in enumerate([("p", "CTC position gain p (1/s$^2$)"),
                                          ("v", "CTC velocity gain v (1/s)"),
                                          ("lambda", "NDO bandwidth lambda (1/s)")]):
        ax = axes[r + 1]
        vals = np.column_stack([g["%s[%d]" % (member, i)] for i in range(12)])
        for i in range(12):
            style = "-" if i < 6 else "--"
            steps(vals[:, i], ax, (VEHICLE_POS_LABELS + VEHICLE_ANG_LABELS + JOINT_LABELS)[i],
                  "C%d" % (i % 6) if i < 6 else "C%d" % (i % 6 + 4), lw=1.1)
            ax.lines[-1].set_linestyle(style)
        pos = vals[np.isfinite(vals)]
        if len(pos) and pos.min() > 0 and pos.max() / pos.min() > 20:
            ax.set_yscale("log")
        ax.set_ylabel(ylabel)
    # Did the search improve on its feasible seed? cost against seed_cost, message by message.
    ax = axes[4]
    for k, i in enumerate(instances):
        m = inst == i
        tag = "instance %d " % i if len(instances) > 1 else ""
        ax.plot(t[m], cost[m], ls="-", lw=0.8, marker="o", ms=4, color="C%d" % (2 * k % 10),
                label=tag + "cost (solution)")
        if "seed_cost" in g:
            ax.plot(t[m], seed[m], ls="--", lw=0.8, marker="s", ms=5, mfc="none",
                    color="C%d" % ((2 * k + 1) % 10), label=tag + "seed_cost (feasible seed)")
        bad = m & (feas == 0)
        if bad.any():
            ax.plot(t[bad], cost[bad], ls="none", marker="x", ms=7, color="r")
    if "seed_cost" in g:
        both = np.isfinite(cost) & np.isfinite(seed)
        below = int(np.count_nonzero(cost[both] < seed[both]))
        cost_note = "cost < seed_cost in %d of %d messages (%.0f%%)" % (
            below, int(both.sum()), 100.0 * below / both.sum() if both.any() else 0.0)
        drawn = np.r_[cost[both], seed[both]]
    else:
        cost_note = "no seed_cost column in uvms_gains.csv (a recording from before it)"
        ax.text(0.5, 0.5, cost_note + ": cost only", ha="center", va="center",
                transform=ax.transAxes, fontsize=11, color="0.25")
        drawn = cost[np.isfinite(cost)]
    if len(drawn) and drawn.min() > 0:
        ax.set_yscale("log")
        if drawn.max() / drawn.min() < 10:
            # Within a decade the default log labels read "2 x 10^0": plain numbers instead.
            from matplotlib.ticker import FormatStrFormatter
            ax.yaxis.set_major_formatter(FormatStrFormatter("%.3g"))
            ax.yaxis.set_minor_formatter(FormatStrFormatter("%.3g"))
    ax.set_ylabel("evaluation cost (-)%s" % (", log" if ax.get_yscale() == "log" else ""))
    ax.set_title(cost_note, fontsize=10)
    for ax in axes:
        ax.grid(True, alpha=0.4)
        if defaults_until is not None:
            ax.axvspan(run.t[0] if run.n else 0.0, defaults_until, color="0.85", zorder=0,
                       label="scenario default gains" if ax is axes[0] else None)
    axes[0].legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    axes[1].legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8,
                   title="DOF (dashed: joints)", title_fontsize=8)
    axes[4].legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    axes[-1].set_xlabel("simulated time (s)")
    footnote(fig, "uvms_gains.csv, %d messages; in use = command (gains_instance, gains_seq); %s"
             % (rows, cost_note))
    fig.tight_layout(rect=(0, 0.01, 1, 1))
    cols = [t, inst, g["seq"], g["state_seq"], feas, g["gamma"], cost, seed, t_use, t_use_end] + \
        [g["%s[%d]" % (m, i)] for m in ("p", "v", "lambda") for i in range(12)] + \
        [np.ones(rows)]
    out.save(fig, name, header, cols, "%d gains messages, %d in use" % (rows, int(used.sum())))


# Per group: DOF indices, labels of the gains (q coordinates) and of tau_applied (body wrench,
# joints), the group's name in the CSV, the column title.
GAIN_GROUPS = [(list(range(6)), VEHICLE_POS_LABELS + VEHICLE_ANG_LABELS, WRENCH_LABELS,
                "vehicle", "vehicle (DOFs 0-5: x, y, z, roll, pitch, yaw)"),
               (list(range(6, 12)), JOINT_LABELS, JOINT_LABELS, "joints", "joints (DOFs 6-11)")]
TAU_LIMITS = [FORCE_LIMIT_N] * 3 + [MOMENT_LIMIT_NM] * 3 + [JOINT_LIMIT_NM] * 6
AT_LIMIT = 1e-9  # margin at or below this: tau_applied was clipped to the eq. 39 limit


def fig_gains_k(run, out):
    """The gains in use at each state (CTC p, v and the H-infinity K_i = W_i X_i^-1) beside the
    eq. 39 torque margin, per group: where the online gains vary and where the torque limit
    binds."""
    import numpy as np
    plt = out.plt
    name = "gains_k"
    title = "Gains in use (CTC p, v; H-infinity K = W X$^{-1}$) and the eq. 39 torque margin"
    header = ["state_seq", "t_s", "gains_instance", "gains_seq"] + \
        ["p_%s_per_s2" % k for k in DOF_KEYS] + ["v_%s_per_s" % k for k in DOF_KEYS] + \
        ["K_e_%s_per_s2" % k for k in DOF_KEYS] + ["K_de_%s_per_s" % k for k in DOF_KEYS] + \
        ["margin_%s" % grp[3] for grp in GAIN_GROUPS] + ["decim_step"]
    n = run.n
    vals = {m: np.full((n, 12), np.nan) for m in ("p", "v", "K_e", "K_de")}
    g_inst, g_seq = np.full(n, np.nan), np.full(n, np.nan)
    notes, defaults_until = [], None
    g, rows, t = load_gains(run, arr("p", 12) + arr("v", 12) + arr("x11", 12) +
                            arr("x12", 12) + arr("x22", 12) + arr("w1", 12) + arr("w2", 12))
    if rows == 0:
        notes.append("no optimiser gains in this recording")
    else:
        use = InUse(run, g, rows, t)
        k_e, k_de = feedback_gains(g)
        per_msg = {"p": np.column_stack([g["p[%d]" % i] for i in range(12)]),
                   "v": np.column_stack([g["v[%d]" % i] for i in range(12)]),
                   "K_e": k_e, "K_de": k_de}
        r = use.at_state
        ok = r >= 0
        for m in vals:
            vals[m][ok] = per_msg[m][r[ok]]
        g_inst[ok], g_seq[ok] = g["instance"][r[ok]], g["seq"][r[ok]]
        g_seq[r == -2] = 0  # the command's own convention for the scenario's defaults
        if use.note:
            notes.append(use.note)
        defaults_until = use.defaults_until
        if not ok.any() and not use.note:
            notes.append("no state with known gains in use")
    # eq. 39 margin from the torque the plant applied (after saturation), state by state.
    tau_names = arr("tau_applied", 12)
    margin = {grp[3]: np.full(n, np.nan) for grp in GAIN_GROUPS}
    worst = {}
    if all(run.state_topic.has(c) for c in tau_names):
        st = run.state(tau_names)
        ratio = np.abs(np.column_stack([st[c] for c in tau_names])) / np.array(TAU_LIMITS)
        for ids, _, labels, key, _ in GAIN_GROUPS:
            margin[key] = 1.0 - ratio[:, ids].max(axis=1)
            hit = margin[key] <= AT_LIMIT
            # The channel that is at its limit most often (or the closest one if none is).
            if hit.any():
                which = np.argmax(ratio[hit][:, ids], axis=1)
                ch = labels[int(np.bincount(which, minlength=len(ids)).argmax())]
            else:
                ch = labels[int(np.nanargmax(np.nanmax(ratio[:, ids], axis=0)))] if n else "-"
            worst[key] = (float(np.nanmin(margin[key])) if n else math.nan,
                          float(hit.mean()) if n else 0.0, ch)
    else:
        notes.append("no tau_applied in uvms_state.csv: no torque margin")
    idx, step = run.draw, run.step
    tt = run.t[idx]
    fig, axes = plt.subplots(5, 2, figsize=(15, 16), sharex=True)
    rows_spec = [("p", "CTC position gain p (1/s$^2$)"),
                 ("v", "CTC velocity gain v (1/s)"),
                 ("K_e", "H-inf K$_e$ = (W X$^{-1}$)$_1$ (1/s$^2$), signed"),
                 ("K_de", "H-inf K$_{de}$ = (W X$^{-1}$)$_2$ (1/s), signed")]
    for c, (ids, labels, _, key, col_title) in enumerate(GAIN_GROUPS):
        for r, (m, ylabel) in enumerate(rows_spec):
            ax = axes[r, c]
            y = vals[m][idx][:, ids]
            for k, lab in enumerate(labels):
                ax.plot(tt, y[:, k], color="C%d" % k, lw=1.1, drawstyle="steps-post", label=lab)
            pos = y[np.isfinite(y)]
            if not len(pos):
                ax.text(0.5, 0.5, "no data: no known gains in use", ha="center", va="center",
                        transform=ax.transAxes, fontsize=10, color="0.25")
            if m in ("p", "v") and len(pos) and pos.min() > 0 and pos.max() / pos.min() > 20:
                ax.set_yscale("log")
            else:
                ax.ticklabel_format(axis="y", useOffset=False)  # gains near 400 read as 400
            if defaults_until is not None:
                ax.axvspan(run.t[0] if n else 0.0, defaults_until, color="0.85", zorder=0,
                           label="scenario default gains (not recorded)")
            ax.set_ylabel(ylabel, fontsize=9)
            ax.grid(True, alpha=0.4)
        axes[0, c].set_title(col_title, fontsize=11)
        axes[0, c].legend(loc="best", fontsize=7, ncol=3, framealpha=0.85)
        ax = axes[4, c]
        y = margin[key][idx]
        ax.plot(tt, y, color="k", lw=1.1, label="min over the group of 1 - |tau_i| / tau_max_i")
        hit = y <= AT_LIMIT
        if hit.any():
            ax.plot(tt[hit], y[hit], ls="none", marker="o", ms=3, color="r",
                    label="at the limit (tau clipped)")
        ax.axhline(0.0, color="r", ls="--", lw=1.0, label="eq. 39 limit (margin 0)")
        ax.set_ylim(-0.05, 1.05)
        ax.set_ylabel("eq. 39 torque margin (-)", fontsize=9)
        ax.grid(True, alpha=0.4)
        ax.legend(loc="best", fontsize=7, framealpha=0.85)
        if key in worst:
            lo, frac, ch = worst[key]
            ax.set_title("min margin %.3g; at the limit in %.1f%% of states (mostly %s)"
                         % (lo, 100.0 * frac, ch) if frac > 0 else
                         "min margin %.3g (%s); never at the limit" % (lo, ch), fontsize=9)
        ax.set_xlabel("simulated time (s)")
    fig.suptitle(title + ("\n" + "; ".join(notes) if notes else ""), fontsize=12)
    footnote(fig, "in use = command (gains_instance, gains_seq); u_i = K_e e_i + K_de de_i, "
             "e = q - q_d, so the stiffness is p - K_e and the damping v - K_de; margin from "
             "state tau_applied, eq. 39 limits %g N, %g N m, %g N m; %s"
             % (FORCE_LIMIT_N, MOMENT_LIMIT_NM, JOINT_LIMIT_NM, decim_text(step, n)))
    fig.tight_layout(rect=(0, 0.012, 1, 1))
    cols = [run.seq[idx], tt, g_inst[idx], g_seq[idx]] + \
        [vals[m][idx][:, i] for m in ("p", "v", "K_e", "K_de") for i in range(12)] + \
        [margin[grp[3]][idx] for grp in GAIN_GROUPS] + [np.full(len(idx), step)]
    known = int(np.count_nonzero(np.isfinite(g_inst)))
    out.save(fig, name, header, cols, "%d points, gains drawn at %d of %d states"
             % (len(idx), known, n) + ("; " + "; ".join(notes) if notes else ""))


FIGURES = [fig_ee_error, fig_ee_path, fig_kinematics, fig_disturbance, fig_gains, fig_gains_k]


def main():
    ap = argparse.ArgumentParser(
        prog=PROG, formatter_class=argparse.RawDescriptionHelpFormatter,
        description=__doc__.split("\nusage:")[0])
    ap.add_argument("csv_dir", help="folder written by `uvms-bag export RUN.db --csv DIR`")
    ap.add_argument("out_dir", help="folder for the PNGs and their data CSVs (created)")
    ap.add_argument("--vehicle", type=int, default=None,
                    help="vehicle id to plot (default: the first in uvms_state.csv)")
    ap.add_argument("--max-points", type=int, default=5000,
                    help="at most this many points per line (default 5000)")
    a = ap.parse_args()
    if a.max_points < 2:
        note("--max-points must be at least 2")
        return 2
    state_path = os.path.join(a.csv_dir, "uvms_state.csv")
    if not os.path.isfile(state_path):
        note("no uvms_state.csv in %s (export a recording with `uvms-bag export RUN.db --csv "
             "DIR`)" % a.csv_dir)
        return 2
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        import numpy  # noqa: F401
    except ImportError as e:
        note("needs matplotlib and numpy (apt install python3-matplotlib python3-numpy): %s" % e)
        return 1
    try:
        os.makedirs(a.out_dir, exist_ok=True)
    except OSError as e:
        note("cannot create %s: %s" % (a.out_dir, e.strerror))
        return 1
    try:
        run = Run(a.csv_dir, a.vehicle, a.max_points)
    except (DataError, OSError) as e:
        note(str(e))
        return 1
    if run.n == 0:
        note("%s has no samples%s" % (state_path, "" if run.vehicle is None
                                      else " of vehicle %d" % run.vehicle))
        return 1
    out = Out(a.out_dir, plt)
    for fig in FIGURES:
        try:
            fig(run, out)
        except (DataError, OSError) as e:
            note("%s: %s" % (fig.__name__[4:], e))
            out.problems += 1
            plt.close("all")
        except Exception as e:  # a bug or data this script does not expect: keep the others
            note("%s: failed: %s: %s" % (fig.__name__[4:], type(e).__name__, e))
            out.problems += 1
            plt.close("all")
    return 1 if out.problems else 0


if __name__ == "__main__":
    sys.exit(main())
