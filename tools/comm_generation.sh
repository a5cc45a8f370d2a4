#!/usr/bin/env bash
# Issue 13 targets: one generation of the full `communication` config on numba2d (300 genomes x 10 trials x
# 2000 ticks x 4 robots), with 2 worker processes and with 1; /usr/bin/time: wall and the CPU of the
# process tree (user + sys, workers included). Usage: tools/comm_generation.sh [OUTDIR]
set -u
OUT=${1:-/tmp/transfer}
mkdir -p "$OUT"
export PYTHONPATH=${PYTHONPATH:-$PWD}
T=(/usr/bin/time -f "wall=%e s user=%U s sys=%S s maxrss=%M kB")
log() { echo "[$(date -u +%H:%M:%S)] $*" | tee -a "$OUT/study.log"; }
for N in 2 1; do
  rm -rf "$OUT/comm_n$N"
  log "evolve communication, 1 generation, -n $N (load: $(cut -d' ' -f1-3 /proc/loadavg))"
  "${T[@]}" -o "$OUT/comm_n$N.time" python -m swarm2d.cli evolve communication --backend numba2d -n $N \
     --set algorithm.generations=1 --out "$OUT/comm_n$N" > "$OUT/comm_n$N.log" 2>&1
  log "  rc=$? $(tail -1 "$OUT/comm_n$N.time") (load: $(cut -d' ' -f1-3 /proc/loadavg))"
done
