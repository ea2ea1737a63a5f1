#!/usr/bin/env bash
# Recorder benchmarks (bench/README.md, "Recorder"): (i) sustained recording throughput:
# a lockstep grasp recording (optimizer.instances=0, S s) is played back with
# `uvms-bag play --rate 0` into a fresh `uvms-recorder`, K times; samples/s and MB/s over the
# recorded span (first to last reception), lost samples, backlog; (ii) the recorder's CPU share
# during the grasp scenario in realtime (R s of wall time, every 1 kHz topic).
#
#   bench/recorder_throughput.sh [--duration S] [--realtime R] [--alternations K] [--out DIR] [--bin DIR]
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo="$(dirname "$here")"
PY=/usr/bin/python3
duration=30
realtime=60
alternations=3
out="$repo/build/bench-recorder"
bin="$repo/build/release/bin"
usage() { sed -n '2,8p' "$0" | sed 's/^# \{0,1\}//'; }
while [[ $# -gt 0 ]]; do
  case "$1" in
    --duration) duration="$2"; shift 2 ;;
    --realtime) realtime="$2"; shift 2 ;;
    --alternations) alternations="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    --bin) bin="$2"; shift 2 ;;
    -h|--help) usage; exit 0 ;;
    *) echo "unknown argument: $1" >&2; usage >&2; exit 3 ;;
  esac
done
for b in uvms-compose uvms-recorder uvms-bag; do
  [[ -x "$bin/$b" ]] || { echo "no $bin/$b: build the release preset or pass --bin DIR" >&2; exit 2; }
done
scenario="$repo/deploy/scenarios/grasp.yaml"
mkdir -p "$out"
domain=226

echo "recording the source: grasp lockstep, $duration s, no optimiser"
rm -rf "$out/source"
"$bin/uvms-compose" up "$scenario" --out "$out/source" --domain "$domain" --quiet \
  --set "duration_s=$duration" --set optimizer.instances=0 --set recorder.plots=false >/dev/null

for k in $(seq 1 "$alternations"); do
  dst="$out/replay-$k.db"
  rm -f "$dst" "$out/replay-$k.json"
  "$bin/uvms-recorder" --scenario "$out/source/scenario.resolved.yaml" --domain $((domain + 1)) \
    --set "recorder.file=$dst" --metrics "$out/replay-$k.json" >"$out/replay-$k.log" 2>&1 &
  rec=$!
  sleep 1.5
  "$bin/uvms-bag" play "$out/source/run.db" --rate 0 --domain $((domain + 1)) \
    --topics uvms/state,uvms/command,uvms/estimate,uvms/reference,uvms/truth >"$out/play-$k.log" 2>&1
  kill -INT "$rec"; wait "$rec" || true
  "$bin/uvms-bag" info "$dst" --json >"$out/replay-$k.info.json"
done

echo "recorder CPU share: grasp realtime, $realtime s"
rm -rf "$out/realtime"
"$bin/uvms-compose" up "$scenario" --out "$out/realtime" --domain $((domain + 2)) --quiet \
  --set clock=realtime --set "duration_s=$realtime" --set recorder.plots=false >/dev/null || true

"$PY" - "$out" "$alternations" <<'PYEOF'
import json, os, statistics, sys
out, k = sys.argv[1], int(sys.argv[2])
rows = []
for i in range(1, k + 1):
    info = json.load(open(os.path.join(out, "replay-%d.info.json" % i)))
    m = json.load(open(os.path.join(out, "replay-%d.json" % i)))["summary"]["recorder"]
    span = info["duration_s"]
    rows.append({"samples": info["samples"], "span_s": span,
                 "samples_per_s": info["samples"] / span, "MB_per_s": info["payload_bytes"] / span / 1e6,
                 "lost": m["lost"], "backlog_max": m["backlog_max"], "cpu_share": m["cpu_share"]})
    print("alt %d: %d samples in %.2f s: %.0f samples/s, %.2f MB/s, lost %d, backlog max %d, cpu %.2f"
          % (i, rows[-1]["samples"], span, rows[-1]["samples_per_s"], rows[-1]["MB_per_s"],
             m["lost"], m["backlog_max"], m["cpu_share"]))
rt = json.load(open(os.path.join(out, "realtime", "summary.json")))
rec = rt.get("recorder", {})
res = {"throughput": rows,
       "median_samples_per_s": statistics.median(r["samples_per_s"] for r in rows),
       "median_MB_per_s": statistics.median(r["MB_per_s"] for r in rows),
       "realtime": {"duration_s": rt.get("sim_duration_s"), "recorder": rec,
                    "recording_check": rt.get("recording_check")},
       "nproc": os.cpu_count(), "loadavg": os.getloadavg()}
json.dump(res, open(os.path.join(out, "recorder_throughput.json"), "w"), indent=1)
print("median throughput: %.0f samples/s, %.2f MB/s" % (res["median_samples_per_s"], res["median_MB_per_s"]))
print("realtime grasp %.0f s: recorder cpu_share %.3f, backlog_max %s, lost %s, check %s"
      % (rt.get("sim_duration_s") or 0, rec.get("cpu_share", float("nan")), rec.get("backlog_max"),
         rec.get("lost"), (rt.get("recording_check") or {}).get("ok")))
print("wrote", os.path.join(out, "recorder_throughput.json"))
PYEOF
