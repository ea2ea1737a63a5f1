#!/usr/bin/env bash
# Solves per second of the online optimiser with 1 and 2 instances on saved snapshots, outside a
# run (no DDS, no plant): `uvms-optimizer solve-bench` alone (pinned to core 0), then as 2
# concurrent processes pinned to cores 0 and 1, interleaved K times. See
# bench/README_optimizer.md ("Optimiser scaling").
#
#   bench/optimizer_scaling.sh [--solves N] [--alternations K] [--snapshots FILE]
#                              [--max-evals M] [--out DIR] [--bin DIR]
#
# Each process solves N times (warm-started, cycling through the snapshots, the scenario's
# algorithm and budget unless --max-evals) and reports solves_per_s. Pair throughput = the sum
# of the two processes' solves_per_s; scaling = pair throughput / alone (per alternation, then
# the median). Target: scaling >= 1.8 on 2 cores. Each process also reports its CPU share
# (CPU time / wall time): below 100 % means other work shared its core. Without --snapshots, DIR/compare/snapshots.json
# is used, made first if missing by `uvms-optimizer compare --scenario deploy/scenarios/grasp.yaml
# --out DIR/compare --algorithms wolf_pack --max-evals 1000`. Writes DIR/optimizer_scaling.json.
# Defaults: N = 100, K = 3, DIR = build/bench-optimizer, --bin: build/release/bin, else the most
# recently built optimised build/*/bin with uvms-optimizer.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo="$(dirname "$here")"
PY=/usr/bin/python3

solves=100
alternations=3
snapshots=""
max_evals=""
out="$repo/build/bench-optimizer"
bin=""
scenario="$repo/deploy/scenarios/grasp.yaml"

usage() { sed -n '2,18p' "$0" | sed 's/^# \{0,1\}//'; }
need_value() { [[ $# -ge 2 && -n "$2" ]] || { echo "$1 needs a value" >&2; exit 3; }; }
while [[ $# -gt 0 ]]; do
  case "$1" in
    --solves) need_value "$@"; solves="$2"; shift 2 ;;
    --alternations) need_value "$@"; alternations="$2"; shift 2 ;;
    --snapshots) need_value "$@"; snapshots="$2"; shift 2 ;;
    --max-evals) need_value "$@"; max_evals="$2"; shift 2 ;;
    --out) need_value "$@"; out="$2"; shift 2 ;;
    --bin) need_value "$@"; bin="$2"; shift 2 ;;
    -h|--help) usage; exit 0 ;;
    *) echo "unknown argument: $1 (see --help)" >&2; exit 3 ;;
  esac
done
[[ "$solves" =~ ^[1-9][0-9]*$ ]] || { echo "--solves must be a positive integer" >&2; exit 3; }
[[ "$alternations" =~ ^[1-9][0-9]*$ ]] || { echo "--alternations must be a positive integer" >&2; exit 3; }
[[ -z "$max_evals" || "$max_evals" =~ ^[1-9][0-9]*$ ]] || { echo "--max-evals must be a positive integer" >&2; exit 3; }
[[ -x "$PY" ]] || { echo "no $PY (needed for the report)" >&2; exit 2; }

# --- binary --------------------------------------------------------------------------------
build_type() { sed -n 's/^CMAKE_BUILD_TYPE:STRING=//p' "$1/../CMakeCache.txt" 2>/dev/null; }
optimised() {  # Release or RelWithDebInfo, no sanitizers
  local t; t="$(build_type "$1")"
  [[ "$t" == Release || "$t" == RelWithDebInfo ]] &&
    ! grep -q '^UVMS_SANITIZE:BOOL=ON' "$1/../CMakeCache.txt" 2>/dev/null
}
if [[ -z "$bin" ]]; then
  if [[ -x "$repo/build/release/bin/uvms-optimizer" ]]; then
    bin="$repo/build/release/bin"
  else
    mapfile -t cands < <(ls -1t "$repo"/build/*/bin/uvms-optimizer 2>/dev/null || true)
    for c in "${cands[@]}"; do
      if optimised "${c%/*}"; then bin="${c%/*}"; break; fi
    done
  fi
fi
if [[ -z "$bin" || ! -x "$bin/uvms-optimizer" ]]; then
  echo "cannot find uvms-optimizer in an optimised build: build it or pass --bin DIR" >&2
  exit 2
fi
opt="$bin/uvms-optimizer"
[[ -f "$scenario" ]] || { echo "no scenario $scenario" >&2; exit 2; }
mkdir -p "$out"

# --- snapshots -----------------------------------------------------------------------------
if [[ -z "$snapshots" ]]; then
  snapshots="$out/compare/snapshots.json"
  if [[ ! -f "$snapshots" ]]; then
    echo "no $snapshots: making it (uvms-optimizer compare, wolf_pack, 1000 evaluations)"
    rc=0
    "$opt" compare --scenario "$scenario" --out "$out/compare" --algorithms wolf_pack \
      --max-evals 1000 --quiet >"$out/compare.log" 2>&1 || rc=$?
    [[ $rc -eq 0 && -f "$snapshots" ]] ||
      { echo "uvms-optimizer compare failed (exit $rc); see $out/compare.log" >&2; exit 1; }
  fi
fi
[[ -f "$snapshots" ]] || { echo "no snapshots file $snapshots" >&2; exit 2; }

# --- pinning -------------------------------------------------------------------------------
cores=$(nproc)
pin0=() pin1=()
if command -v taskset >/dev/null 2>&1 && [[ $cores -ge 2 ]]; then
  pin0=(taskset -c 0) pin1=(taskset -c 1)
else
  echo "warning: taskset missing or fewer than 2 cores ($cores): running unpinned" >&2
fi
extra=()
[[ -n "$max_evals" ]] && extra=(--max-evals "$max_evals")

# bench NAME DIR INSTANCE PIN...: one solve-bench process, DIR/NAME.json.
bench() {
  local name="$1" dir="$2" instance="$3"
  shift 3
  "$@" "$opt" solve-bench --scenario "$scenario" --snapshots "$snapshots" --solves "$solves" \
    --instance "$instance" "${extra[@]}" --json "$dir/$name.json" >"$dir/$name.log" 2>&1
}

echo "optimiser scaling: $solves solves per process, $alternations alternations, snapshots $snapshots"
echo "binary: $opt ($(build_type "$bin" || true) build)"
echo "machine: $cores cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ *//'), load $(cut -d' ' -f1-3 /proc/loadavg)"
for ((k = 1; k <= alternations; k++)); do
  dir="$out/alt$k"
  rm -rf "$dir"
  mkdir -p "$dir"
  rc=0
  bench alone "$dir" 0 "${pin0[@]}" || rc=$?
  [[ $rc -eq 0 ]] || { echo "solve-bench (alone) exited with $rc; see $dir/alone.log" >&2; exit 1; }
  bench pair0 "$dir" 0 "${pin0[@]}" &
  p0=$!
  bench pair1 "$dir" 1 "${pin1[@]}" &
  p1=$!
  rc0=0 rc1=0
  wait "$p0" || rc0=$?
  wait "$p1" || rc1=$?
  [[ $rc0 -eq 0 && $rc1 -eq 0 ]] ||
    { echo "solve-bench (pair) exited with $rc0/$rc1; see $dir/pair*.log" >&2; exit 1; }
  "$PY" -c 'import json, sys
a, b, c = (json.load(open(sys.argv[1] + "/" + n + ".json")) for n in ("alone", "pair0", "pair1"))
pair = b["solves_per_s"] + c["solves_per_s"]
share = lambda j: 100 * j.get("cpu_share", float("nan"))
print("  alternation %s: alone %.1f solves/s; pair %.1f + %.1f = %.1f solves/s; scaling %.2f"
      " (CPU share %.0f %%; %.0f %%, %.0f %%)"
      % (sys.argv[2], a["solves_per_s"], b["solves_per_s"], c["solves_per_s"], pair,
         pair / a["solves_per_s"], share(a), share(b), share(c)))' \
    "$dir" "$k"
done

"$PY" - "$out" "$alternations" "$solves" "$snapshots" "$opt" "$cores" "${#pin0[@]}" <<'EOF'
import json, os, statistics, sys
out, K, solves, snapshots, opt, cores, pinned = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4], sys.argv[5], int(sys.argv[6]), sys.argv[7] != "0"
runs = []
for k in range(1, K + 1):
    d = os.path.join(out, "alt%d" % k)
    a, b, c = (json.load(open(os.path.join(d, n + ".json"))) for n in ("alone", "pair0", "pair1"))
    pair = b["solves_per_s"] + c["solves_per_s"]
    runs.append(dict(alone=a, pair=[b, c], alone_solves_per_s=a["solves_per_s"],
                     pair_solves_per_s=pair, scaling=pair / a["solves_per_s"]))
med = lambda key: statistics.median(r[key] for r in runs)
m = dict(alone_solves_per_s=med("alone_solves_per_s"), pair_solves_per_s=med("pair_solves_per_s"),
         scaling=med("scaling"))
first = runs[0]["alone"]
cpu = ""
for line in open("/proc/cpuinfo"):
    if line.startswith("model name"):
        cpu = line.split(":", 1)[1].strip(); break
met = m["scaling"] >= 1.8
print()
print("medians over %d alternations (%s, budget %d evaluations per solve, %d snapshots):"
      % (K, first.get("algorithm"), first.get("budget", 0), first.get("snapshots", 0)))
print("  1 instance : %.1f solves/s (%.0f evaluations/s)" % (m["alone_solves_per_s"], statistics.median(r["alone"]["evals_per_s"] for r in runs)))
print("  2 instances: %.1f solves/s together" % m["pair_solves_per_s"])
shares = [100 * j.get("cpu_share", float("nan")) for r in runs for j in [r["alone"]] + r["pair"]]
print("  CPU share of the processes (CPU time / wall time): %.0f..%.0f %% (below 100 %%: the cores"
      " were shared with other work)" % (min(shares), max(shares)))
print("  scaling %.2f (target >= 1.8 on 2 cores: %s; per alternation: %s); nproc %d%s"
      % (m["scaling"], "MET" if met else "NOT MET", " ".join("%.2f" % r["scaling"] for r in runs),
         cores, "" if pinned else ", unpinned"))
report = dict(snapshots=snapshots, binary=opt, solves_per_process=solves, alternations=K,
              algorithm=first.get("algorithm"), budget=first.get("budget"), pinned=pinned,
              machine=dict(nproc=cores, cpu=cpu, loadavg=open("/proc/loadavg").read().split()[:3]),
              runs=runs, median=m, target="pair solves/s >= 1.8 x alone", target_met=met)
json.dump(report, open(os.path.join(out, "optimizer_scaling.json"), "w"), indent=2)
print("wrote " + os.path.join(out, "optimizer_scaling.json"))
EOF
