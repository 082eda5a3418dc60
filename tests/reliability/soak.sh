#!/usr/bin/env bash
# Soak test (docs/RELIABILITY.md): edgecarved in real-time replay over a long
# generated drive, with socket clients querying meshes and stats and a
# watcher throughout; samples RSS, file descriptors, threads and frame counts
# every few seconds; at the end checks every snapshot on disk (parseable,
# edge-manifold, consistently oriented, finite) and prints a summary.
#
#   tests/reliability/soak.sh [minutes]          default 25
# Environment: EDGECARVE_BUILD_DIR (default <repo>/build), SOAK_DIR (default
# /tmp/edgecarve-soak; the drive is generated there once and reused),
# SOAK_PERIOD_S (sampling period, default 5).
# The drive: 2 frames/s at 2 m/s (1 m between frames, as the test drives at
# 10 Hz and 10 m/s), junction turns, enough frames for the duration.
# Exit status 0 when the daemon survived, exited 0 and every snapshot was sound.
set -euo pipefail

repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
build="${EDGECARVE_BUILD_DIR:-$repo/build}"
minutes="${1:-25}"
soak="${SOAK_DIR:-/tmp/edgecarve-soak}"
period="${SOAK_PERIOD_S:-5}"
fps=2
frames=$((minutes * 60 * fps + 120))
py=/usr/bin/python3 # Debian's, standard library only

mkdir -p "$soak"
drive_root="$soak/drive"
if [[ ! -f "$soak/drive.frames" || "$(cat "$soak/drive.frames")" -lt "$frames" ]]; then
  rm -rf "$drive_root"
  echo "soak: generating $frames frames into $drive_root"
  "$build/bin/edgecarve-sim" --out "$drive_root" --frames "$frames" --fps "$fps" --speed 2 \
    --width 620 --height 188 --fx 360 --fy 360 --cx 310 --cy 94 --no-lidar --no-gt-mesh \
    --supersampling 1 --seed 5 --path turns --quiet
  echo "$frames" >"$soak/drive.frames"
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
  --socket "$sock" --rate realtime >"$run/daemon.log" 2>&1 &
pid=$!
children=()
cleanup() {
  for c in "${children[@]}"; do kill "$c" 2>/dev/null || true; done
  kill "$pid" 2>/dev/null || true
}
trap cleanup EXIT
for _ in $(seq 200); do [[ -S "$sock" ]] && break; sleep 0.1; done
ctl=("$build/bin/edgecarvectl" --socket "$sock")

# Clients throughout: a full mesh every 3 s, a 30 m crop every second, a watcher.
(while kill -0 "$pid" 2>/dev/null; do
  "${ctl[@]}" mesh -o "$run/client-mesh.ply" >/dev/null 2>>"$run/client-errors.log" ||
    echo "mesh failed $(date +%s)" >>"$run/client-errors.log"
  sleep 3
done) &
children+=($!)
(while kill -0 "$pid" 2>/dev/null; do
  "${ctl[@]}" mesh --center 0,0,0 --radius 30 -o /dev/null >/dev/null 2>>"$run/client-errors.log" ||
    echo "crop failed $(date +%s)" >>"$run/client-errors.log"
  sleep 1
done) &
children+=($!)
("${ctl[@]}" watch -x $((minutes * 60 + 60)) >"$run/watch.log" 2>&1 || true) &
children+=($!)

echo "t_s,rss_kb,hwm_kb,fds,threads,taken,processed,dropped_stale,dropped_no_pose,points,cells,triangles,retired_chunks,snapshots,snapshot_failures,state" >"$run/samples.csv"
start=$(date +%s)
end=$((start + minutes * 60))
while kill -0 "$pid" 2>/dev/null && (($(date +%s) < end)); do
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
"$py" - "$run" "$alive" "$rc" <<'EOF'
import csv, os, struct, sys
run, alive, rc = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])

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
names = sorted(n for n in os.listdir(state) if n.startswith("mesh-") or n == "latest.ply")
ok = True
for n in names:
    try:
        nv, nf = check_ply(os.path.join(state, n))
        print(f"soak: {n}: {nv} vertices, {nf} triangles: sound")
    except Exception as e:  # noqa
        ok = False
        print(f"soak: {n}: BAD: {e}")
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
last = rows[-1]
print(f"soak: last sample: {dict(last)}")
errors = os.path.join(run, "client-errors.log")
# The file also holds edgecarvectl's MESH header lines (stderr); failures say "failed".
nerr = sum(1 for l in open(errors) if " failed " in l) if os.path.exists(errors) else 0
print(f"soak: client failures {nerr}; daemon alive at the end {bool(alive)}, exit status {rc}")
sys.exit(0 if ok and alive and rc == 0 and nerr == 0 else 1)
EOF
status=$?
grep -E "summary" "$run/daemon.log" | sed 's/^/soak: daemon /' || true
echo "soak: results in $run"
exit $status
