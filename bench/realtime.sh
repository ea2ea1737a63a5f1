#!/usr/bin/env bash
# Real-time mode against the machine's own floor, in one script (DESIGN.md section 10.3; see
# bench/README.md, "Real time").
#
#   bench/realtime.sh [--duration S] [--json FILE] [--scenario FILE] [--bin DIR] [--out DIR]
#                     [--vendor fastdds,cyclonedds] [--set KEY=VALUE ...]
#
# With --vendor (default: the scenario's dds.vendor), steps 2 and 3 run once per vendor
# (--set dds.vendor=V) after the one cyclictest, and the figures are printed side by side.
# 1. cyclictest (rt-tests) on the idle machine: one thread at SCHED_FIFO at the loops'
#    priority (50, uvms-compose's default for plant, observer and controller), 1 kHz, S
#    seconds, memory locked: wake-up latency p50, p99 and the share later than 1 ms.
# 2. The grasp in realtime with the full graph (recorder, plant, observer, controller, one
#    optimiser), S seconds: late commands (command k not at the plant by tick k + 1), deadline
#    misses, loop latency (state published -> command received), ee RMS, the recording check.
# 3. The same scenario in lockstep, S seconds: ee RMS.
# Prints the figures side by side and writes them to FILE (default OUT/realtime.json) with the
# keys late_commands_share, plant_deadline_misses, controller_deadline_misses,
# loop_latency_us {p50, p99, max}, ee_rms_realtime_m, ee_rms_lockstep_m and
# cyclictest {p50_us, p99_us, over_1ms_share}, and the targets checked.
# Needs root (or CAP_SYS_NICE) for SCHED_FIFO; without it the figures are measured anyway
# and the script says so. Installs rt-tests if it is missing (apt-get, as root).
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo="$(dirname "$here")"
PY=/usr/bin/python3

duration=30
json=""
out="$repo/build/bench-realtime"
bin=""
scenario="$repo/deploy/scenarios/grasp.yaml"
priority=50
sets=()

usage() { sed -n '2,23p' "$0" | sed 's/^# \{0,1\}//'; }
vendor_list=""

while [[ $# -gt 0 ]]; do
  case "$1" in
    --duration) duration="$2"; shift 2 ;;
    --json) json="$2"; shift 2 ;;
    --scenario) scenario="$2"; shift 2 ;;
    --bin) bin="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    --set) sets+=(--set "$2"); shift 2 ;;
    --vendor) vendor_list="$2"; shift 2 ;;
    -h|--help) usage; exit 0 ;;
    *) echo "bench/realtime.sh: unknown argument: $1" >&2; usage >&2; exit 3 ;;
  esac
done
[[ "$duration" =~ ^[0-9]+$ && "$duration" -ge 1 ]] ||
  { echo "bench/realtime.sh: --duration must be a whole number of seconds >= 1" >&2; exit 3; }
[[ -f "$scenario" ]] || { echo "bench/realtime.sh: no scenario $scenario" >&2; exit 2; }
vendors=()
if [[ -n "$vendor_list" ]]; then
  IFS=, read -r -a vendors <<<"$vendor_list"
  for v in "${vendors[@]}"; do
    [[ "$v" == fastdds || "$v" == cyclonedds ]] ||
      { echo "bench/realtime.sh: --vendor: unknown vendor '$v' (fastdds, cyclonedds)" >&2; exit 3; }
  done
else
  vendors=(default)
fi

needed=(uvms-compose uvms-plant uvms-observer uvms-controller uvms-optimizer uvms-recorder)
has_bins() {
  local b
  for b in "${needed[@]}"; do [[ -x "$1/$b" ]] || return 1; done
}
if [[ -z "$bin" ]]; then
  for c in "$repo/build/release/bin" "$repo/build/ci/bin"; do
    if has_bins "$c"; then bin="$c"; break; fi
  done
fi
if [[ -z "$bin" ]] || ! has_bins "$bin"; then
  echo "bench/realtime.sh: cannot find ${needed[*]}: build them (deploy/setup) or pass --bin DIR" >&2
  exit 2
fi

if ! command -v cyclictest > /dev/null; then
  if [[ $(id -u) -eq 0 ]] && command -v apt-get > /dev/null; then
    echo "bench/realtime.sh: installing rt-tests (cyclictest)"
    apt-get update -qq > /dev/null && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq rt-tests > /dev/null
  else
    echo "bench/realtime.sh: cyclictest is missing: apt-get install rt-tests (as root)" >&2
    exit 2
  fi
fi

mkdir -p "$out"
json="${json:-$out/realtime.json}"
rm -rf "$out"/realtime-run* "$out"/lockstep-run*

echo "bench/realtime.sh: 1/3 cyclictest, SCHED_FIFO $priority, 1 kHz, ${duration} s (idle machine)"
# -h: a histogram of 1 us buckets up to 10 ms; -q: only the summary at the end.
cyclictest -m -q -t 1 -p "$priority" -i 1000 -D "${duration}s" -h 10000 > "$out/cyclictest.txt" 2> "$out/cyclictest.err" ||
  { echo "bench/realtime.sh: cyclictest failed (see $out/cyclictest.err)" >&2; exit 1; }

for v in "${vendors[@]}"; do
  vset=(); suffix=""
  if [[ "$v" != default ]]; then vset=(--set "dds.vendor=$v"); suffix="-$v"; fi
  echo "bench/realtime.sh: 2/3 realtime grasp, full graph, ${duration} s${suffix:+ ($v)}"
  "$bin/uvms-compose" up "$scenario" --quiet --out "$out/realtime-run$suffix" --set clock=realtime \
    --set duration_s="$duration" --set recorder.plots=false "${sets[@]}" "${vset[@]}" > "$out/realtime-run$suffix.log" 2>&1 ||
    { echo "bench/realtime.sh: the realtime run failed (see $out/realtime-run$suffix.log)" >&2; exit 1; }

  echo "bench/realtime.sh: 3/3 lockstep grasp, ${duration} s${suffix:+ ($v)}"
  "$bin/uvms-compose" up "$scenario" --quiet --out "$out/lockstep-run$suffix" --set clock=lockstep \
    --set duration_s="$duration" --set recorder.plots=false "${sets[@]}" "${vset[@]}" > "$out/lockstep-run$suffix.log" 2>&1 ||
    { echo "bench/realtime.sh: the lockstep run failed (see $out/lockstep-run$suffix.log)" >&2; exit 1; }
done

"$PY" - "$out" "$json" "$duration" "$priority" "${vendors[@]}" <<'EOF'
import json, re, sys
out, path, duration, priority = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
vendors = sys.argv[5:]

# cyclictest's histogram: "NNNNNN CCCCCC" per 1 us bucket, then "# Histogram Overflows: N".
buckets, overflows = {}, 0
for line in open(f"{out}/cyclictest.txt"):
    m = re.match(r"^(\d+)\s+(\d+)\s*$", line)
    if m:
        buckets[int(m.group(1))] = int(m.group(2))
    m = re.match(r"^# Histogram Overflows:\s+(\d+)", line)
    if m:
        overflows = int(m.group(1))
total = sum(buckets.values()) + overflows
if total == 0:
    sys.exit("bench/realtime.sh: cyclictest gave no samples")
def pct(q):
    want, seen = q * total, 0
    for us in sorted(buckets):
        seen += buckets[us]
        if seen >= want:
            return float(us)
    return float(max(buckets) + 1)  # in the overflow
over_1ms = (sum(c for us, c in buckets.items() if us > 1000) + overflows) / total
cyc = {"p50_us": pct(0.5), "p99_us": pct(0.99), "over_1ms_share": over_1ms, "samples": total}

def load(run):
    s = json.load(open(f"{out}/{run}/summary.json"))
    nodes = {}
    for n in ("plant", "controller", "observer", "optimizer"):
        try:
            nodes[n] = json.load(open(f"{out}/{run}/metrics/{n}.json"))
        except OSError:
            nodes[n] = {}
    return s, nodes
def figures(suffix):
    rt, rtn = load("realtime-run" + suffix)
    ls, _ = load("lockstep-run" + suffix)
    steps = rt.get("steps") or 0
    late = rtn["plant"].get("summary", {}).get("late_commands", 0)
    res = {
        "duration_s": duration,
        "late_commands_share": late / steps if steps else None,
        "late_commands": late,
        "steps": steps,
        "plant_deadline_misses": rt.get("plant_deadline_misses"),
        "controller_deadline_misses": rt.get("controller_deadline_misses"),
        "loop_latency_us": rt.get("loop_latency_us"),
        "ee_rms_realtime_m": rt.get("ee_error_rms_m"),
        "ee_rms_lockstep_m": ls.get("ee_error_rms_m"),
        "saturated_steps_realtime": rt.get("saturated_steps"),
        "recording_check_realtime": (rt.get("recording_check") or {}).get("ok"),
        "plant_wake_us": rtn["plant"].get("plant", {}).get("loop", {}).get("wake_us"),
        "sched": {n: rtn[n].get("sched") for n in rtn},
        "cyclictest": cyc,
    }
    lat = res["loop_latency_us"] or {}
    share = res["late_commands_share"]
    ratio = (res["ee_rms_realtime_m"] / res["ee_rms_lockstep_m"]
             if res["ee_rms_realtime_m"] and res["ee_rms_lockstep_m"] else None)
    res["ee_rms_ratio"] = ratio
    res["targets"] = {
        "late_commands_share <= max(1 %, 2 x cyclictest over_1ms_share)":
            share is not None and share <= max(0.01, 2 * cyc["over_1ms_share"]),
        "loop latency p99 <= 1 ms": bool(lat) and lat["p99"] <= 1000.0,
        "ee RMS realtime <= 2 x lockstep": ratio is not None and ratio <= 2.0,
    }
    return res

per = {v: figures("" if v == "default" else "-" + v) for v in vendors}
res = dict(per[vendors[0]])
if vendors != ["default"]:
    res["vendor"] = vendors[0]
    res["vendors"] = per
json.dump(res, open(path, "w"), indent=2)

def f(v, fmt):
    return "-" if v is None else fmt.format(v)
names = vendors if vendors != ["default"] else ["measured"]
print()
print(f"{'figure':<44} " + " ".join(f"{n:>22}" for n in names))
print(f"{'cyclictest wake-up p50 / p99 (us)':<44} {cyc['p50_us']:>12.0f} / {cyc['p99_us']:<6.0f}")
print(f"{'cyclictest wake-ups later than 1 ms':<44} {100 * cyc['over_1ms_share']:>21.3f} %")
def row(label, cell):
    print(f"{label:<44} " + " ".join(f"{cell(per[v]):>22}" for v in vendors))
row("plant loop wake-up p50 / p99 (us)", lambda r: f"{f((r['plant_wake_us'] or {}).get('p50'), '{:.0f}')} / {f((r['plant_wake_us'] or {}).get('p99'), '{:.0f}')}")
row("late commands (share of steps)", lambda r: f"{r['late_commands']} = {f(None if r['late_commands_share'] is None else 100 * r['late_commands_share'], '{:.3f}')} %")
row("plant deadline misses", lambda r: f(r['plant_deadline_misses'], '{:d}'))
row("controller deadline misses", lambda r: f(r['controller_deadline_misses'], '{:d}'))
row("loop latency p50 / p99 / max (us)", lambda r: "{} / {} / {}".format(*(f((r['loop_latency_us'] or {}).get(k), '{:.0f}') for k in ('p50', 'p99', 'max'))))
row("ee RMS realtime / lockstep (mm)", lambda r: f"{f(r['ee_rms_realtime_m'] and 1e3 * r['ee_rms_realtime_m'], '{:.4f}')} / {f(r['ee_rms_lockstep_m'] and 1e3 * r['ee_rms_lockstep_m'], '{:.4f}')}")
row("ee RMS ratio", lambda r: f(r['ee_rms_ratio'], 'x{:.2f}'))
row("recording check (realtime run)", lambda r: str(r['recording_check_realtime']))
print()
for v in vendors:
    for k, ok in per[v]["targets"].items():
        print(f"  {'ok  ' if ok else 'MISS'} {'' if v == 'default' else v + ': '}{k}")
print(f"\nbench/realtime.sh: wrote {path}")
EOF
