#!/usr/bin/env bash
# Wall time of a run on one machine with ranks and threads traded: the default
# build (1 rank × 2 threads), the mpi build on 1 rank × 2 threads, and the mpi
# build on 2 ranks × 1 thread. Runs alternate, R of each; prints each run's
# wall time (summary.json's wall_s, the stepping loop with its frames and
# checkpoints, set-up excluded) and the medians, with their ratios to the
# default build measured in the same session.
#
#   benches/ranks.sh                      # dam-break-3d to t = 0.004 s, R = 3
#   SCENE=dam-break-2d END=0.05 R=5 benches/ranks.sh
#   SCENE=sedov-3d SET=particles.spacing=0.03125 END=0.002 benches/ranks.sh   # the gas solver
set -euo pipefail
cd "$(dirname "$0")/.."
SCENE=${SCENE:-dam-break-3d}
END=${END:-0.004}
R=${R:-3}
SET=${SET:-}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cargo build --release --quiet && cp target/release/sph "$work/sph-default"
cargo build --release --quiet --features mpi && cp target/release/sph "$work/sph-mpi"
mpirun=(mpirun --allow-run-as-root --oversubscribe)
run() { # NAME COMMAND…: one run into its own folder; prints wall_s
    local name=$1
    shift
    local set=()
    [ -n "$SET" ] && set=(--set "$SET")
    "$@" run "$SCENE" "${set[@]}" --end-time "$END" --out "$work/$name" --overwrite >/dev/null
    python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["wall_s"])' "$work/$name/summary.json"
}
declare -A times
for r in $(seq "$R"); do
    times[default]+="$(run default "$work/sph-default" --threads 2) "
    times[mpi1x2]+="$(run mpi1x2 "${mpirun[@]}" --bind-to none -n 1 "$work/sph-mpi" --threads 2) "
    times[mpi2x1]+="$(run mpi2x1 "${mpirun[@]}" --bind-to core -n 2 "$work/sph-mpi" --threads 1) "
done
python3 - "$SCENE" "$END" "${times[default]}" "${times[mpi1x2]}" "${times[mpi2x1]}" <<'EOF'
import statistics, sys
scene, end, *runs = sys.argv[1:]
names = ["default build, 1 rank x 2 threads", "mpi build, mpirun -n 1, 2 threads", "mpi build, mpirun -n 2, 1 thread each"]
medians = []
for name, text in zip(names, runs):
    values = [float(v) for v in text.split()]
    medians.append(statistics.median(values))
    print(f"{name:40s} median {medians[-1]:7.2f} s   runs {' '.join(f'{v:.2f}' for v in values)}")
for name, m in zip(names[1:], medians[1:]):
    print(f"{name:40s} / default: {m / medians[0]:.3f}")
print(f"({scene} to t = {end} s)")
EOF
