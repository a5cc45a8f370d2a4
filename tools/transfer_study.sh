#!/usr/bin/env bash
# Issue 13 point 5: evolve both quick configs on numba2d (seeds from $SEEDS), then `swarm2d transfer`
# each run's best genome to pymunk2d and pybullet3d with numba2d as the reference (50 trials).
# Serial, one process at a time (the machine is shared); /usr/bin/time gives wall, user and sys CPU.
# Usage: tools/transfer_study.sh [OUTDIR]   (run from the repository root; PYTHONPATH=$PWD)
set -u
OUT=${1:-/tmp/transfer}
SEEDS=${SEEDS:-"1 2 3"}
TRIALS=${TRIALS:-50}
mkdir -p "$OUT"
export PYTHONPATH=${PYTHONPATH:-$PWD}
T=(/usr/bin/time -f "wall=%e s user=%U s sys=%S s maxrss=%M kB")
log() { echo "[$(date -u +%H:%M:%S)] $*" | tee -a "$OUT/study.log"; }
log "commit $(git rev-parse HEAD)"
for S in $SEEDS; do
  for C in quick_task_switching quick_communication; do
    tag=$([ $C = quick_task_switching ] && echo qts || echo qc)_$S
    log "evolve $C seed $S -> $OUT/$tag"
    "${T[@]}" -o "$OUT/$tag.evolve.time" python -m swarm2d.cli evolve $C --backend numba2d --seed $S -n 1 \
       --out "$OUT/$tag" > "$OUT/$tag.evolve.log" 2>&1
    log "  rc=$? $(cat "$OUT/$tag.evolve.time" | tail -1)"
    log "transfer $tag"
    "${T[@]}" -o "$OUT/$tag.transfer.time" python -m swarm2d.cli transfer "$OUT/$tag" --trials $TRIALS -n 1 \
       --backends numba2d,pymunk2d,pybullet3d --out "$OUT/$tag/transfer" > "$OUT/$tag.transfer.log" 2>&1
    log "  rc=$? $(cat "$OUT/$tag.transfer.time" | tail -1)"
  done
done
log done
