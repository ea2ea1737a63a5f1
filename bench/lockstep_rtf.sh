#!/usr/bin/env bash
# Real-time factor of the grasp scenario in lockstep over DDS (uvms-compose: plant, observer,
# controller), next to the raw Fast DDS round trip that bounds it and the in-process harness
# (uvms-sim, no DDS), interleaved K times. See bench/README.md ("Lockstep real-time factor").
#
#   bench/lockstep_rtf.sh [--duration S] [--alternations K] [--out DIR] [--bin DIR]
#                         [--vendor fastdds,cyclonedds] [--count N] [--rate-hz R] [--warmup W]
#                         [--diagnostics]
#
# Per alternation (all with --set optimizer.instances=0: fixed gains, no solves), for each
# vendor V of --vendor (default cyclonedds, the default vendor) in turn: (i) uvms-compose up deploy/scenarios/grasp.yaml
# --set duration_s=S --set dds.vendor=V --quiet (real_time_factor, loop_latency_us, wall_s from
# summary.json); (ii) the raw round trip of V as bench/dds_roundtrip.sh runs it
# (uvms-bench-roundtrip-raw or -raw-cyclone, N = 5000 round trips at R = 1000 Hz); then
# (iii) uvms-sim --scenario deploy/scenarios/grasp.yaml --set duration_s=S (real_time_factor).
# Target: lockstep RTF >= 0.7 x (1 ms / raw round-trip p50) for the first vendor; with both
# vendors, Cyclone's RTF / Fast DDS's (issue 15: >= 1.5). Writes DIR/lockstep_rtf.json.
# --diagnostics adds, per alternation, where the lockstep step goes: lockstep-ctc (the grasp
# graph with law ctc: the observer runs, the controller does not wait for estimates),
# lockstep-pc (plant + controller alone, law ctc) and raw-thread (raw pong replying from its
# main thread, the path of a node that waits on its reader).
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo="$(dirname "$here")"
PY=/usr/bin/python3

duration=10
alternations=3
count=5000
rate=1000
warmup=200
diagnostics=0
out="$repo/build/bench-lockstep"
bin=""
scenario="$repo/deploy/scenarios/grasp.yaml"
profiles="$repo/deploy/qos/fastdds_profiles.xml"

usage() { sed -n '2,21p' "$0" | sed 's/^# \{0,1\}//'; }
vendor_list=cyclonedds  # the default vendor; --vendor fastdds,cyclonedds compares them
while [[ $# -gt 0 ]]; do
  case "$1" in
    --duration) duration="$2"; shift 2 ;;
    --alternations) alternations="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    --bin) bin="$2"; shift 2 ;;
    --count) count="$2"; shift 2 ;;
    --rate-hz) rate="$2"; shift 2 ;;
    --warmup) warmup="$2"; shift 2 ;;
    --vendor) vendor_list="$2"; shift 2 ;;
    --diagnostics) diagnostics=1; shift ;;
    -h|--help) usage; exit 0 ;;
    *) echo "unknown argument: $1" >&2; usage >&2; exit 3 ;;
  esac
done

IFS=, read -r -a vendors <<<"$vendor_list"
for v in "${vendors[@]}"; do
  [[ "$v" == fastdds || "$v" == cyclonedds ]] || { echo "--vendor: unknown vendor '$v' (fastdds, cyclonedds)" >&2; exit 3; }
done
cyclone_config="$repo/deploy/qos/cyclonedds.xml"

# --- binaries ------------------------------------------------------------------------------
needed=(uvms-compose uvms-plant uvms-observer uvms-controller uvms-sim uvms-bench-roundtrip-raw
        uvms-bench-roundtrip-raw-cyclone)
has_bins() {
  local b
  for b in "${needed[@]}"; do [[ -x "$1/$b" ]] || return 1; done
}
build_type() { sed -n 's/^CMAKE_BUILD_TYPE:STRING=//p' "$1/../CMakeCache.txt" 2>/dev/null; }
optimised() {  # Release or RelWithDebInfo, no sanitizers
  local t; t="$(build_type "$1")"
  [[ "$t" == Release || "$t" == RelWithDebInfo ]] &&
    ! grep -q '^UVMS_SANITIZE:BOOL=ON' "$1/../CMakeCache.txt" 2>/dev/null
}
if [[ -z "$bin" ]]; then
  if has_bins "$repo/build/release/bin"; then
    bin="$repo/build/release/bin"
  else
    # the most recently built optimised build/*/bin holding every binary
    mapfile -t cands < <(ls -1t "$repo"/build/*/bin/uvms-compose 2>/dev/null || true)
    for c in "${cands[@]}"; do
      if has_bins "${c%/*}" && optimised "${c%/*}"; then bin="${c%/*}"; break; fi
    done
  fi
fi
if [[ -z "$bin" ]] || ! has_bins "$bin"; then
  echo "cannot find ${needed[*]} in one optimised build: build them or pass --bin DIR" >&2
  exit 2
fi
[[ -f "$scenario" ]] || { echo "no scenario $scenario" >&2; exit 2; }
[[ -f "$profiles" ]] || { echo "no profiles file $profiles" >&2; exit 2; }
mkdir -p "$out"

# Private domain per DDS run: 200..230, starting at a random offset and advancing every run.
domain_offset=$((RANDOM % 31))
run_no=0
next_domain() { domain=$((200 + (domain_offset + run_no) % 31)); run_no=$((run_no + 1)); }

run_timeout=$(awk -v s="$duration" 'BEGIN { printf "%d", s * 30 + 60 }')
pair_timeout=$(( (warmup + count) / rate + 60 ))

# run_compose NAME DIR [--set ...]: one uvms-compose run, run folder DIR/NAME.
run_compose() {
  local name="$1" dir="$2/$1" rc=0
  shift 2
  next_domain
  rm -rf "$dir"
  # optimizer.instances=0: the DDS pace of plant, observer and controller (issue 4's target);
  # with the optimiser the solves set the pace (bench/README.md, optimiser section).
  timeout "$((run_timeout + 30))" "$bin/uvms-compose" up "$scenario" --set "duration_s=$duration" \
    --set optimizer.instances=0 --set "$three_nodes" "$@" --quiet --domain "$domain" --timeout "$run_timeout" --out "$dir" >"$dir.log" 2>&1 || rc=$?
  [[ $rc -eq 0 ]] || echo "  $name (domain $domain): uvms-compose exited with $rc; see $dir.log" >&2
  "$PY" -c 'import json, sys
name, domain = sys.argv[2], sys.argv[3]
try: j = json.load(open(sys.argv[1]))
except (OSError, ValueError): print("  %s: no summary.json" % name); sys.exit(0)
lat = j.get("loop_latency_us") or {}
f = lambda x: float("nan") if x is None else float(x)
print("  %-13s (domain %s): %s, RTF %.3f, wall %.2f s, %s steps, loop latency p50 %.1f us p99 %.1f us"
      % (name, domain, j.get("outcome"), f(j.get("real_time_factor")), f(j.get("wall_s")),
         j.get("steps"), f(lat.get("p50")), f(lat.get("p99"))))' "$dir/summary.json" "$name" "$domain"
}

# run_raw NAME DIR [pong args]: one raw ping/pong pair (NAME raw-cyclone: on the Cyclone C
# API, else on Fast DDS), DIR/NAME.json.
run_raw() {
  local name="$1" dir="$2" pong_pid rc=0 exe="$bin/uvms-bench-roundtrip-raw"
  shift 2
  [[ "$name" == raw-cyclone ]] && exe="$bin/uvms-bench-roundtrip-raw-cyclone"
  next_domain
  rm -f "$dir/$name.json"
  timeout "$pair_timeout" "$exe" --role pong --domain "$domain" \
    --profiles "$profiles" --cyclone-config "$cyclone_config" "$@" >"$dir/$name.log.pong" 2>&1 &
  pong_pid=$!
  timeout "$pair_timeout" "$exe" --role ping --domain "$domain" \
    --profiles "$profiles" --cyclone-config "$cyclone_config" --count "$count" --rate-hz "$rate" \
    --warmup "$warmup" --json "$dir/$name.json" >"$dir/$name.log" 2>&1 || rc=$?
  wait "$pong_pid" || true
  [[ $rc -eq 0 ]] || echo "  $name (domain $domain): ping exited with $rc; see $dir/$name.log" >&2
  printf '  %-13s (domain %s): %s\n' "$name" "$domain" "$(tail -n 1 "$dir/$name.log" | sed 's/^raw[a-z-]*: //')"
}
raw_name() { [[ "$1" == cyclonedds ]] && echo raw-cyclone || echo raw; }

# run_sim DIR: the in-process harness, DIR/sim.json.
run_sim() {
  local dir="$1" rc=0
  rm -f "$dir/sim.json"
  timeout "$run_timeout" "$bin/uvms-sim" --scenario "$scenario" --set "duration_s=$duration" \
    --set optimizer.instances=0 --out "$dir/sim.json" >"$dir/sim.log" 2>&1 || rc=$?
  [[ $rc -eq 0 ]] || echo "  harness: uvms-sim exited with $rc; see $dir/sim.log" >&2
  "$PY" -c 'import json, sys
try: j = json.load(open(sys.argv[1]))
except (OSError, ValueError): print("  harness: no sim.json"); sys.exit(0)
print("  %-13s: RTF %.2f, wall %.3f s" % ("harness", j["real_time_factor"], j["wall_s"]))' "$dir/sim.json"
}

three_nodes='processes=[{name: plant, command: uvms-plant, ends_run: true}, {name: observer, command: uvms-observer}, {name: controller, command: uvms-controller}]'
two_nodes='processes=[{name: plant, command: uvms-plant, ends_run: true}, {name: controller, command: uvms-controller}]'

echo "lockstep RTF: grasp, duration_s=$duration, $alternations alternations, vendors ${vendors[*]}; raw round trip $count at ${rate} Hz"
bt="$(build_type "$bin" || true)"
echo "binaries: $bin (${bt:-unknown} build)"
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ *//'), load $(cut -d' ' -f1-3 /proc/loadavg)"
for ((k = 1; k <= alternations; k++)); do
  dir="$out/alt$k"
  mkdir -p "$dir"
  echo "--- alternation $k/$alternations"
  for v in "${vendors[@]}"; do
    run_compose "lockstep-$v" "$dir" --set "dds.vendor=$v"
    run_raw "$(raw_name "$v")" "$dir"
  done
  run_sim "$dir"
  if [[ $diagnostics -eq 1 ]]; then
    run_compose lockstep-ctc "$dir" --set controller.law=ctc --set "dds.vendor=${vendors[0]}"
    run_compose lockstep-pc "$dir" --set controller.law=ctc --set "dds.vendor=${vendors[0]}" \
      --set "$two_nodes"
    [[ "${vendors[0]}" == fastdds ]] && run_raw raw-thread "$dir" --reply-in thread
  fi
done

"$PY" - "$out" "$alternations" "$duration" "$count" "$rate" "$diagnostics" "$vendor_list" <<'EOF'
import json, math, os, statistics, sys
out, K, duration, count, rate = sys.argv[1], int(sys.argv[2]), float(sys.argv[3]), int(sys.argv[4]), float(sys.argv[5])
diagnostics = sys.argv[6] == "1"
vendors = sys.argv[7].split(",")
raw_of = {"fastdds": "raw", "cyclonedds": "raw-cyclone"}
first_raw = raw_of[vendors[0]]
nan = float("nan")
lockstep_names = ["lockstep-" + v for v in vendors] + (["lockstep-ctc", "lockstep-pc"] if diagnostics else [])
raw_names = [raw_of[v] for v in vendors] + (["raw-thread"] if diagnostics and vendors[0] == "fastdds" else [])

def load(p):
    try:
        return json.load(open(p))
    except (OSError, ValueError):
        return {}

def num(x):
    try:
        return nan if x is None else float(x)
    except (TypeError, ValueError):
        return nan

def med(xs):
    xs = [x for x in xs if not math.isnan(x)]
    return statistics.median(xs) if xs else nan

def lockstep(c):
    lat = c.get("loop_latency_us") or {}
    plant = ((c.get("nodes") or {}).get("plant") or {}).get("plant") or {}
    steps, wall = num(c.get("steps")), num(c.get("wall_s"))
    step_us = wall / steps * 1e6 if steps > 0 else nan
    return dict(outcome=c.get("outcome"), deterministic=c.get("deterministic"), domain=c.get("domain"),
                real_time_factor=num(c.get("real_time_factor")), wall_s=wall, steps=steps,
                degraded_steps=num(c.get("degraded_steps")), ack_timeouts=num(plant.get("ack_timeouts")),
                loop_latency_p50_us=num(lat.get("p50")), loop_latency_p99_us=num(lat.get("p99")),
                loop_latency_max_us=num(lat.get("max")), step_us=step_us,
                outside_loop_latency_us=step_us - num(lat.get("p50")))

def raw(r):
    return dict(domain=r.get("domain"), p50_us=num(r.get("p50_us")), p99_us=num(r.get("p99_us")),
                mean_us=num(r.get("mean_us")), received=r.get("received"), lost=r.get("lost"))

runs = []
for k in range(1, K + 1):
    d = os.path.join(out, "alt%d" % k)
    row = {n: lockstep(load(os.path.join(d, n, "summary.json"))) for n in lockstep_names}
    row.update({n: raw(load(os.path.join(d, n + ".json"))) for n in raw_names})
    s = load(os.path.join(d, "sim.json"))
    row["harness"] = dict(real_time_factor=num(s.get("real_time_factor")), wall_s=num(s.get("wall_s")),
                          steps=num(s.get("steps")))
    row["lockstep"] = row["lockstep-" + vendors[0]]  # the first vendor: target and diagnostics
    if len(vendors) > 1:
        a, b = row["lockstep-cyclonedds"]["real_time_factor"], row["lockstep-fastdds"]["real_time_factor"]
        row["rtf_cyclone_over_fastdds"] = a / b if b > 0 else nan
    p50 = row[first_raw]["p50_us"]
    row["target_rtf"] = 0.7 * 1000.0 / p50 if p50 > 0 else nan
    row["loop_latency_over_raw_p50"] = row["lockstep"]["loop_latency_p50_us"] / p50 if p50 > 0 else nan
    row["target_met"] = (not math.isnan(row["target_rtf"])) and row["lockstep"]["real_time_factor"] >= row["target_rtf"]
    runs.append(row)

print()
print("%-4s %-10s %9s %8s %9s %8s %8s %7s %4s %8s" % ("alt", "vendor", "lockstep", "step us", "lat p50",
                                                      "raw p50", "target", "lat/raw", "met", "harness"))
for k, r in enumerate(runs, 1):
    for v in vendors:
        L = r["lockstep-" + v]
        rp = r[raw_of[v]]["p50_us"]
        tgt = 0.7 * 1000.0 / rp if rp > 0 else nan
        print("%-4d %-10s %9.3f %8.1f %9.1f %8.1f %8.3f %7.2f %4s %8.2f" % (
            k, v, L["real_time_factor"], L["step_us"], L["loop_latency_p50_us"], rp, tgt,
            L["loop_latency_p50_us"] / rp if rp > 0 else nan,
            "yes" if L["real_time_factor"] >= tgt else "no", r["harness"]["real_time_factor"]))

median = {}
for n in ["lockstep"] + lockstep_names + raw_names + ["harness"]:
    keys = [key for key, v in runs[0][n].items() if isinstance(v, float)]
    median[n] = {key: med([r[n][key] for r in runs]) for key in keys}
m = median
m["loop_latency_over_raw_p50"] = med([r["loop_latency_over_raw_p50"] for r in runs])
m["target_rtf"] = 0.7 * 1000.0 / m[first_raw]["p50_us"] if m[first_raw]["p50_us"] > 0 else nan
met = (not math.isnan(m["target_rtf"])) and m["lockstep"]["real_time_factor"] >= m["target_rtf"]
m["harness"]["step_us"] = 1000.0 / m["harness"]["real_time_factor"] if m["harness"]["real_time_factor"] > 0 else nan
L = m["lockstep"]

print()
print("medians over %d alternations (grasp, %.0f s simulated):" % (K, duration))
print("  lockstep RTF %.3f (%.1f us per step; loop latency p50 %.1f us, p99 %.1f us; %.1f us outside it)"
      % (L["real_time_factor"], L["step_us"], L["loop_latency_p50_us"], L["loop_latency_p99_us"],
         L["outside_loop_latency_us"]))
print("  (%s) raw round trip p50 %.1f us (p99 %.1f us); loop latency / raw p50 = %.2f"
      % (vendors[0], m[first_raw]["p50_us"], m[first_raw]["p99_us"], m["loop_latency_over_raw_p50"]))
vendor_cmp = {}
if len(vendors) > 1:
    per = [r["rtf_cyclone_over_fastdds"] for r in runs]
    c, f = m["lockstep-cyclonedds"], m["lockstep-fastdds"]
    vendor_cmp = dict(per_alternation=per, median=med(per),
                      of_medians=c["real_time_factor"] / f["real_time_factor"] if f["real_time_factor"] > 0 else nan,
                      target=1.5)
    for v in vendors:
        x = m["lockstep-" + v]
        print("  %-10s lockstep RTF %.3f (%.1f us per step; loop latency p50 %.1f us), raw round trip p50 %.1f us"
              % (v, x["real_time_factor"], x["step_us"], x["loop_latency_p50_us"], m[raw_of[v]]["p50_us"]))
    print("  Cyclone / Fast DDS lockstep RTF: median of per-alternation ratios %.3f (%s), ratio of medians %.3f; target >= 1.5: %s"
          % (vendor_cmp["median"], " ".join("%.3f" % x for x in per), vendor_cmp["of_medians"],
             "MET" if vendor_cmp["median"] >= 1.5 else "NOT MET"))
print("  target 0.7 x (1 ms / raw p50) = %.3f: %s (per alternation: %s)"
      % (m["target_rtf"], "MET" if met else "NOT MET", " ".join("yes" if r["target_met"] else "no" for r in runs)))
print("  in-process harness RTF %.2f (%.1f us per step)" % (m["harness"]["real_time_factor"], m["harness"]["step_us"]))
breakdown = {}
if diagnostics:
    print()
    print("diagnostics (medians):")
    for n in lockstep_names:
        x = m[n]
        print("  %-13s RTF %6.3f  step %6.1f us  loop latency p50 %6.1f us  p99 %7.1f us"
              % (n, x["real_time_factor"], x["step_us"], x["loop_latency_p50_us"], x["loop_latency_p99_us"]))
    for n in raw_names:
        print("  %-13s round trip p50 %6.1f us  p99 %7.1f us" % (n, m[n]["p50_us"], m[n]["p99_us"]))
    # Per alternation differences, then their medians.
    def dmed(f):
        return med([f(r) for r in runs])
    breakdown = dict(
        observer_in_loop_latency_us=dmed(lambda r: r["lockstep"]["loop_latency_p50_us"] - r["lockstep-pc"]["loop_latency_p50_us"]),
        observer_in_step_us=dmed(lambda r: r["lockstep"]["step_us"] - r["lockstep-pc"]["step_us"]),
        waiting_for_estimate_us=dmed(lambda r: r["lockstep"]["loop_latency_p50_us"] - r["lockstep-ctc"]["loop_latency_p50_us"]),
        handoff_us=dmed(lambda r: r["raw-thread"]["p50_us"] - r["raw"]["p50_us"]) if "raw-thread" in raw_names else nan,
        two_node_loop_over_raw_us=dmed(lambda r: r["lockstep-pc"]["loop_latency_p50_us"] - r[first_raw]["p50_us"]),
        outside_loop_latency_us=L["outside_loop_latency_us"])
    print("  by difference (medians of per-alternation differences; runs are seconds apart, so +/- tens of us):")
    print("    observer present (lockstep - lockstep-pc): loop latency p50 %+.1f us, step %+.1f us"
          % (breakdown["observer_in_loop_latency_us"], breakdown["observer_in_step_us"]))
    print("    controller waiting for estimate k-1 (lockstep - lockstep-ctc): loop latency p50 %+.1f us"
          % breakdown["waiting_for_estimate_us"])
    print("    one more thread hand-off (raw-thread - raw): round trip p50 %+.1f us" % breakdown["handoff_us"])
    print("    plant + controller alone vs raw (lockstep-pc loop latency p50 - raw p50): %+.1f us"
          % breakdown["two_node_loop_over_raw_us"])
    print("    step outside the loop latency p50 (RK4, truth write, acknowledgement waits, tail): %.1f us"
          % breakdown["outside_loop_latency_us"])

def clean(o):
    if isinstance(o, float) and math.isnan(o):
        return None
    if isinstance(o, dict):
        return {k: clean(v) for k, v in o.items()}
    if isinstance(o, list):
        return [clean(v) for v in o]
    return o

cpu = ""
for line in open("/proc/cpuinfo"):
    if line.startswith("model name"):
        cpu = line.split(":", 1)[1].strip(); break
report = dict(scenario="grasp", duration_s=duration, alternations=K, raw_count=count, raw_rate_hz=rate,
              machine=dict(nproc=os.cpu_count(), cpu=cpu, loadavg=open("/proc/loadavg").read().split()[:3]),
              runs=runs, median=m, target="lockstep RTF >= 0.7 x (1 ms / raw round-trip p50)",
              vendors=vendors, rtf_cyclone_over_fastdds=vendor_cmp,
              target_rtf=m["target_rtf"], lockstep_rtf=L["real_time_factor"], target_met=met,
              harness_rtf=m["harness"]["real_time_factor"], breakdown_us=breakdown)
json.dump(clean(report), open(os.path.join(out, "lockstep_rtf.json"), "w"), indent=2)
print("wrote " + os.path.join(out, "lockstep_rtf.json"))
EOF
