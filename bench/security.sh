#!/usr/bin/env bash
# The cost of DDS Security, on and off side by side (DESIGN.md section 10.5; see
# bench/README.md, "DDS Security").
#
#   bench/security.sh [--alternations K] [--count N] [--duration S] [--vendor fastdds,cyclonedds]
#                     [--bin DIR] [--out DIR]
#
# Makes a security folder (uvms-compose security init: the grasp graph's identities, and
# bench-ping / bench-pong for the round trip), then per alternation, for each vendor, off and
# then on:
#   (i)  the layer's round trip (uvms-bench-roundtrip, N round trips at 1 kHz, as
#        bench/dds_roundtrip.sh runs it): p50 and p99;
#   (ii) the grasp in lockstep, S seconds, optimizer.instances=0 (uvms-compose up): the
#        real-time factor.
# Prints the medians over the alternations and the on / off ratios; writes OUT/security.json.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo="$(dirname "$here")"
PY=/usr/bin/python3
alternations=3
count=3000
duration=5
vendor_list="fastdds,cyclonedds"
bin=""
out="$repo/build/bench-security"

usage() { sed -n '2,16p' "$0" | sed 's/^# \{0,1\}//'; }
while [[ $# -gt 0 ]]; do
  case "$1" in
    --alternations) alternations="$2"; shift 2 ;;
    --count) count="$2"; shift 2 ;;
    --duration) duration="$2"; shift 2 ;;
    --vendor) vendor_list="$2"; shift 2 ;;
    --bin) bin="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    -h|--help) usage; exit 0 ;;
    *) echo "bench/security.sh: unknown argument: $1" >&2; usage >&2; exit 3 ;;
  esac
done
if [[ -z "$bin" ]]; then
  for d in "$repo/build/release/bin" "$repo/build/ci/bin"; do
    [[ -x "$d/uvms-bench-roundtrip" ]] && { bin="$d"; break; }
  done
fi
[[ -n "$bin" && -x "$bin/uvms-bench-roundtrip" && -x "$bin/uvms-compose" ]] ||
  { echo "bench/security.sh: no uvms-bench-roundtrip (build first: deploy/setup --preset release)" >&2; exit 2; }
IFS=, read -r -a vendors <<<"$vendor_list"

mkdir -p "$out"
sec="$out/security"
rm -rf "$sec"
"$bin/uvms-compose" security init "$sec" --scenario "$repo/deploy/scenarios/grasp.yaml" \
  --identity "bench-ping:bench/ping:bench/pong" --identity "bench-pong:bench/pong:bench/ping" \
  >"$out/security-init.log" 2>&1 || { echo "bench/security.sh: security init failed, see $out/security-init.log" >&2; exit 1; }
results="$out/results.tsv"
: >"$results"
domain=210
for ((a = 1; a <= alternations; a++)); do
  for v in "${vendors[@]}"; do
    for mode in off on; do
      extra=()
      sets=(--set optimizer.instances=0 --set recorder.plots=false --set duration_s="$duration" --set dds.vendor="$v")
      if [[ $mode == on ]]; then
        extra=(--security-dir "$sec")
        sets+=(--set dds.security=on --set dds.security_dir="$sec")
      fi
      common=(--domain "$domain" --vendor "$v" --profiles "$repo/deploy/qos/fastdds_profiles.xml"
              --cyclone-config "$repo/deploy/qos/cyclonedds.xml" "${extra[@]}")
      "$bin/uvms-bench-roundtrip" --role pong "${common[@]}" >"$out/pong.log" 2>&1 &
      pong=$!
      "$bin/uvms-bench-roundtrip" --role ping "${common[@]}" --count "$count" --rate-hz 1000 \
        --json "$out/rt.json" >"$out/ping.log" 2>&1 || echo "bench/security.sh: ping failed ($v $mode), see $out/ping.log"
      wait "$pong" 2>/dev/null || true
      run="$out/run-$v-$mode-$a"
      rm -rf "$run"
      "$bin/uvms-compose" up "$repo/deploy/scenarios/grasp.yaml" --out "$run" --quiet --domain "$domain" \
        "${sets[@]}" >"$out/compose.log" 2>&1 || echo "bench/security.sh: lockstep run failed ($v $mode), see $run"
      "$PY" - "$out/rt.json" "$run/summary.json" "$v" "$mode" "$a" >>"$results" <<'EOF'
import json, sys
rt, summary, v, mode, a = sys.argv[1:6]
try:
    r = json.load(open(rt))
    p50, p99 = r["p50_us"], r["p99_us"]
except Exception:
    p50 = p99 = float("nan")
try:
    rtf = json.load(open(summary))["real_time_factor"]
except Exception:
    rtf = float("nan")
print(f"{v}\t{mode}\t{a}\t{p50}\t{p99}\t{rtf}")
EOF
      rm -f "$out/rt.json"
      echo "bench/security.sh: alternation $a/$alternations, $v, security $mode: $(tail -1 "$results" | cut -f4-)"
    done
  done
done
"$PY" - "$results" "$out/security.json" <<'EOF'
import json, statistics, sys
from collections import defaultdict
rows = defaultdict(lambda: defaultdict(list))
for line in open(sys.argv[1]):
    v, mode, a, p50, p99, rtf = line.split("\t")
    rows[v][mode].append((float(p50), float(p99), float(rtf)))
report = {}
print(f"{'vendor':<11} {'security':<8} {'rt p50 (us)':>12} {'rt p99 (us)':>12} {'lockstep RTF':>13}")
for v, modes in rows.items():
    med = {}
    for mode in ("off", "on"):
        xs = modes.get(mode, [])
        if not xs:
            continue
        med[mode] = [statistics.median(x[i] for x in xs) for i in range(3)]
        print(f"{v:<11} {mode:<8} {med[mode][0]:>12.1f} {med[mode][1]:>12.1f} {med[mode][2]:>13.2f}")
    if "on" in med and "off" in med:
        ratio = {"rt_p50_on_over_off": med["on"][0] / med["off"][0],
                 "rt_p99_on_over_off": med["on"][1] / med["off"][1],
                 "rtf_on_over_off": med["on"][2] / med["off"][2]}
        print(f"{v:<11} on/off   {ratio['rt_p50_on_over_off']:>12.3f} {ratio['rt_p99_on_over_off']:>12.3f} {ratio['rtf_on_over_off']:>13.3f}")
        report[v] = {"off": dict(zip(["rt_p50_us", "rt_p99_us", "rtf"], med["off"])),
                     "on": dict(zip(["rt_p50_us", "rt_p99_us", "rtf"], med["on"])), **ratio,
                     "alternations": len(modes["on"])}
json.dump(report, open(sys.argv[2], "w"), indent=1)
EOF
