#!/usr/bin/env bash
# Soak test (docs/RELIABILITY.md): edgecarved replaying a long generated
# drive, with socket clients querying meshes and stats and a watcher
# throughout; samples RSS, file descriptors, threads and frame counts every
# few seconds; at the end checks every snapshot on disk (parseable,
# edge-manifold, consistently oriented, finite) and prints a summary.
#
#   tests/reliability/soak.sh [minutes]              real time, default 25 min
#   tests/reliability/soak.sh --rate max [frames]    as fast as the core goes,
#                                                    default 10000 frames (10 km)
# Environment: EDGECARVE_BUILD_DIR (default <repo>/build), SOAK_DIR (default
# /tmp/edgecarve-soak; each drive is generated there once and reused),
# SOAK_PERIOD_S (sampling period, default 5).
# Real time: 2 frames/s at 2 m/s (1 m between frames, as the test drives at
# 10 Hz and 10 m/s), junction turns, enough frames for the duration; stops
# after the given minutes. --rate max: the issue's soak, a drive of `frames`
# at 10 Hz and 10 m/s (1 m between frames, the same turns), replayed with
# --rate max (lossless) until the daemon reports the replay finished; the
# clients keep querying until then and for a few samples after.
# Exit status 0 when the daemon survived, exited 0 and every snapshot was sound.
set -euo pipefail

repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
build="${EDGECARVE_BUILD_DIR:-$repo/build}"
rate=realtime
if [[ "${1:-}" == "--rate" ]]; then
  rate="${2:-}"
  shift 2
fi
soak="${SOAK_DIR:-/tmp/edgecarve-soak}"
period="${SOAK_PERIOD_S:-5}"
py=/usr/bin/python3 # Debian's, standard library only
case "$rate" in
  realtime)
    minutes="${1:-25}"
    fps=2
    frames=$((minutes * 60 * fps + 120))
    drive_name=drive
    ;;
  max)
    frames="${1:-10000}"
    fps=10
    minutes=$((frames / fps / 60 + 1)) # sensor time; the replay takes less
    drive_name="drive-max"
    ;;
  *)
    echo "usage: $0 [minutes] | --rate max [frames]" >&2
    exit 2
    ;;
esac

mkdir -p "$soak"
drive_root="$soak/$drive_name"
# A longer drive than needed is fine in real time (the run stops by the
# clock); --rate max replays the whole drive, so it must match exactly.
if [[ ! -f "$soak/$drive_name.frames" ]] ||
  { [[ $rate == realtime ]] && (($(cat "$soak/$drive_name.frames") < frames)); } ||
  { [[ $rate == max ]] && (($(cat "$soak/$drive_name.frames") != frames)); }; then
  rm -rf "$drive_root" "$soak/$drive_name.frames"
  echo "soak: generating $frames frames into $drive_root"
  "$build/bin/edgecarve-sim" --out "$drive_root" --frames "$frames" --fps "$fps" --speed "$fps" \
    --width 620 --height 188 --fx 360 --fy 360 --cx 310 --cy 94 --no-lidar --no-gt-mesh \
    --supersampling 1 --seed 5 --path turns --quiet
  echo "$frames" >"$soak/$drive_name.frames"
fi
drive="$(dirname "$(find "$drive_root" -type d -name image_00 | head -1)")"
run="$soak/run-$(date -u +%Y%m%dT%H%M%SZ)"
mkdir -p "$run"
sock="$run/q.sock"
cat >"$run/c.yaml" <<EOF
log: {progress_period_s: 30}
snapshots: {period_s: 10, keep: 5}
EOF

"$build/bin/edgecarved" --config "$run/c.yaml" --replay "$drive" --state-dir "$run/state" \
  --socket "$sock" --rate "$rate" >"$run/daemon.log" 2>&1 &
pid=$!
children=()
cleanup() {
  for c in "${children[@]}"; do kill "$c" 2>/dev/null || true; done
  kill "$pid" 2>/dev/null || true
}
trap cleanup EXIT
for _ in $(seq 200); do [[ -S "$sock" ]] && break; sleep 0.1; done
ctl=("$build/bin/edgecarvectl" --json --socket "$sock")

# Clients throughout: a full mesh every 3 s, a 30 m crop every second, a
# watcher. edgecarvectl prints each reply's MESH header on stderr (counted).
(while kill -0 "$pid" 2>/dev/null; do
  "${ctl[@]}" mesh -o "$run/client-mesh.ply" >/dev/null 2>>"$run/client-mesh.log" ||
    echo "mesh failed $(date +%s)" >>"$run/client-errors.log"
  sleep 3
done) &
children+=($!)
(while kill -0 "$pid" 2>/dev/null; do
  "${ctl[@]}" mesh --center 0,0,0 --radius 30 -o /dev/null >/dev/null 2>>"$run/client-crop.log" ||
    echo "crop failed $(date +%s)" >>"$run/client-errors.log"
  sleep 1
done) &
children+=($!)
("${ctl[@]}" watch -x $((minutes * 60 + 600)) >"$run/watch.log" 2>&1 || true) &
children+=($!)

echo "t_s,rss_kb,hwm_kb,fds,threads,taken,processed,dropped_stale,dropped_no_pose,points,cells,triangles,retired_chunks,snapshots,snapshot_failures,state" >"$run/samples.csv"
start=$(date +%s)
end=$((start + minutes * 60))
finished_at=""
after_finish=4 # samples taken after a --rate max replay finished
# Every snapshot seen at a sample is copied (latest.ply at that moment) and
# checked at the end, not only the few the daemon keeps.
mkdir -p "$run/seen"
last_seen=""
while kill -0 "$pid" 2>/dev/null; do
  if [[ $rate == realtime ]]; then
    (($(date +%s) < end)) || break
  elif [[ -n $finished_at ]]; then
    ((after_finish-- > 0)) || break
  elif (($(date +%s) > end + 3600)); then
    echo "soak: the replay did not finish within its sensor time + 1 h" >&2
    break
  fi
  stats="$("${ctl[@]}" stats 2>/dev/null || echo '{}')"
  state="$("${ctl[@]}" status 2>/dev/null | jq -r '.state // "?"' || echo '?')"
  rss=$(awk '/^VmRSS:/{print $2}' "/proc/$pid/status")
  hwm=$(awk '/^VmHWM:/{print $2}' "/proc/$pid/status")
  threads=$(awk '/^Threads:/{print $2}' "/proc/$pid/status")
  fds=$(ls "/proc/$pid/fd" | wc -l)
  row=$(jq -r '[.frames.taken, .frames.processed, .frames.dropped_stale, .frames.dropped_no_pose,
                .map.points, .map.cells, .map.triangles, .map.retired_chunks,
                .snapshots.written, .snapshots.failures] | map(. // "") | join(",")' <<<"$stats")
  echo "$(($(date +%s) - start)),$rss,$hwm,$fds,$threads,$row,$state" >>"$run/samples.csv"
  target="$(readlink "$run/state/latest.ply" 2>/dev/null || true)"
  if [[ -n $target && $target != "$last_seen" ]] &&
    cp -L "$run/state/latest.ply" "$run/seen/$(basename "$target")" 2>/dev/null; then
    last_seen=$target
  fi
  if [[ $rate == max && -z $finished_at && $state == finished ]]; then
    finished_at=$(($(date +%s) - start))
    echo "soak: replay finished after $finished_at s"
  fi
  sleep "$period"
done
alive=0
kill -0 "$pid" 2>/dev/null && alive=1
kill -TERM "$pid" 2>/dev/null || true
rc=0
wait "$pid" || rc=$?
for c in "${children[@]}"; do kill "$c" 2>/dev/null || true; done
trap - EXIT

# Every snapshot on disk, and the final one, must be sound.
"$py" - "$run" "$alive" "$rc" "$rate" "$frames" "$finished_at" <<'EOF'
import csv, os, struct, sys
run, alive, rc, rate, frames = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4], int(sys.argv[5])
finished_at = float(sys.argv[6]) if sys.argv[6] else None

def check_ply(path):
    with open(path, "rb") as f:
        data = f.read()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    header = data[:end].decode("ascii", "replace").splitlines()
    assert header[0] == "ply" and "binary_little_endian" in header[1], "not binary PLY"
    nv = nf = 0
    vprops = []
    for line in header:
        t = line.split()
        if t[:2] == ["element", "vertex"]: nv, cur = int(t[2]), "v"
        elif t[:2] == ["element", "face"]: nf, cur = int(t[2]), "f"
        elif t and t[0] == "property" and cur == "v": vprops.append(t[1])
    sizes = {"float": 4, "double": 8, "uchar": 1, "int": 4, "uint": 4}
    vsize = sum(sizes[p] for p in vprops)
    assert vprops[:3] == ["float"] * 3, vprops
    pos = end
    import math
    for i in range(nv):
        x, y, z = struct.unpack_from("<fff", data, pos + i * vsize)
        assert math.isfinite(x) and math.isfinite(y) and math.isfinite(z), "non-finite vertex"
    pos += nv * vsize
    edges = {}
    for i in range(nf):
        n = data[pos]; assert n == 3, "non-triangle"
        a, b, c = struct.unpack_from("<iii", data, pos + 1); pos += 13
        assert max(a, b, c) < nv and min(a, b, c) >= 0 and len({a, b, c}) == 3, "bad indices"
        for u, v in ((a, b), (b, c), (c, a)):
            edges[(u, v)] = edges.get((u, v), 0) + 1
    assert pos == len(data), "trailing or missing bytes"
    bad_edges = sum(1 for (u, v), k in edges.items() if k > 1)  # same direction twice
    und = {}
    for (u, v), k in edges.items():
        key = (min(u, v), max(u, v)); und[key] = und.get(key, 0) + k
    nonmanifold = sum(1 for k in und.values() if k > 2)
    assert bad_edges == 0 and nonmanifold == 0, f"{nonmanifold} non-manifold, {bad_edges} inconsistent"
    return nv, nf

state = os.path.join(run, "state")
names = sorted(n for n in os.listdir(state) if (n.startswith("mesh-") and n.endswith(".ply")) or n == "latest.ply")
ok = True
for n in names:
    try:
        nv, nf = check_ply(os.path.join(state, n))
        print(f"soak: {n}: {nv} vertices, {nf} triangles: sound")
    except Exception as e:  # noqa
        ok = False
        print(f"soak: {n}: BAD: {e}")
seen_dir = os.path.join(run, "seen")
seen = sorted(os.listdir(seen_dir))
seen_bad = 0
for n in seen:
    try:
        check_ply(os.path.join(seen_dir, n))
        os.remove(os.path.join(seen_dir, n))  # sound: not kept (disk)
    except Exception as e:  # noqa
        ok = False
        seen_bad += 1
        print(f"soak: seen/{n}: BAD (kept): {e}")
print(f"soak: {len(seen)} snapshots copied during the run, {len(seen) - seen_bad} sound")
rows = list(csv.DictReader(open(os.path.join(run, "samples.csv"))))
def col(k): return [float(r[k]) for r in rows if r[k] not in ("", None)]
rss, fds, thr = col("rss_kb"), col("fds"), col("threads")
t, taken = col("t_s"), col("taken")
q = max(1, len(rss) // 4)
print(f"soak: {len(rows)} samples over {t[-1]:.0f} s")
print(f"soak: RSS min {min(rss)/1024:.1f} MB, max {max(rss)/1024:.1f} MB; max in the first quarter "
      f"{max(rss[:q])/1024:.1f} MB, in the second half {max(rss[len(rss)//2:])/1024:.1f} MB, "
      f"in the last quarter {max(rss[-q:])/1024:.1f} MB")
print(f"soak: fds {min(fds):.0f}..{max(fds):.0f}, threads {min(thr):.0f}..{max(thr):.0f}")
rates = []
for i in range(0, len(t) - 1, max(1, len(t) // 8)):
    j = min(len(t) - 1, i + max(1, len(t) // 8))
    if t[j] > t[i]: rates.append((taken[j] - taken[i]) / (t[j] - t[i]))
print("soak: frames taken/s per eighth: " + ", ".join(f"{r:.2f}" for r in rates))
# Per eighth of the samples: the largest RSS and the map size at its end.
eighths = [rows[k * len(rows) // 8:(k + 1) * len(rows) // 8] for k in range(8)]
# The minimum is the floor between replies; the maximum includes the
# full-map MESH replies in flight (encoded per request).
print("soak: RSS min per eighth (MB): " + ", ".join(
    f"{min(float(r['rss_kb']) for r in e) / 1024:.1f}" for e in eighths if e))
print("soak: RSS max per eighth (MB): " + ", ".join(
    f"{max(float(r['rss_kb']) for r in e) / 1024:.1f}" for e in eighths if e))
print("soak: triangles at the end of each eighth: " + ", ".join(
    e[-1]["triangles"] or "?" for e in eighths if e))
hwm = col("hwm_kb")
print(f"soak: VmHWM at the end {hwm[-1] / 1024:.1f} MB" if hwm else "soak: no VmHWM")
if rate == "max":
    print(f"soak: --rate max, {frames} frames; replay finished after "
          + (f"{finished_at:.0f} s" if finished_at is not None else "NOT (never reported)"))
last = rows[-1]
print(f"soak: last sample: {dict(last)}")
def count(name, needle):
    path = os.path.join(run, name)
    return sum(1 for l in open(path, errors="replace") if needle in l) if os.path.exists(path) else 0
served_full = count("client-mesh.log", '"class":"MESH"')
served_crop = count("client-crop.log", '"class":"MESH"')
nerr = count("client-errors.log", " failed ")
print(f"soak: clients served {served_full} full meshes, {served_crop} crops; "
      f"{count('watch.log', 'SNAPSHOT')} SNAPSHOT events watched")
print(f"soak: client failures {nerr}; daemon alive at the end {bool(alive)}, exit status {rc}")
finished_ok = rate != "max" or finished_at is not None
sys.exit(0 if ok and alive and rc == 0 and nerr == 0 and finished_ok else 1)
EOF
status=$?
grep -E "summary" "$run/daemon.log" | sed 's/^/soak: daemon /' || true
echo "soak: results in $run"
exit $status
