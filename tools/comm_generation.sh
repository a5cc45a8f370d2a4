#!/usr/bin/env bash
# Issue 13 targets: one generation of the full `communication` config on numba2d (300 genomes x 10 trials x
# 2000 ticks x 4 robots), with 2 worker processes and with 1. tools/proc_cpu.py reports wall time and the
# CPU time (user + sys) of the whole process tree, workers included, sampled from /proc.
# Usage: tools/comm_generation.sh [OUTDIR]
set -u
OUT=${1:-/tmp/transfer}
mkdir -p "$OUT"
export PYTHONPATH=${PYTHONPATH:-$PWD}
HERE=$(dirname "$0")
log() { echo "[$(date -u +%H:%M:%S)] $*" | tee -a "$OUT/study.log"; }
for N in 2 1; do
  rm -rf "$OUT/comm_n$N"
  log "evolve communication, 1 generation, -n $N (load: $(cut -d' ' -f1-3 /proc/loadavg))"
  python "$HERE/proc_cpu.py" python -m swarm2d.cli evolve communication --backend numba2d -n $N \
     --set algorithm.generations=1 --out "$OUT/comm_n$N" > "$OUT/comm_n$N.log" 2>&1
  log "  $(grep proc_cpu: "$OUT/comm_n$N.log") (load: $(cut -d' ' -f1-3 /proc/loadavg))"
done
