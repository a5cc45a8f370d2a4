#!/usr/bin/env bash
# Reproduce one of the thesis's experiments (chapter 5) end to end on a budget:
#   1. swarm2d evolve CONFIG on numba2d with a budget of generation time (--max-time) into OUT/run;
#      resumable: the same command again goes on from the newest checkpoint (its --set, --backend and
#      --init-from are then dropped: the run's config.json holds them), and a larger budget continues a run
#      that spent its;
#   2. swarm2d select: the genome to report (the best-ever and the newest population's best, on
#      validation trials of their own) into OUT/run/selected_genome.json;
#   3. swarm2d analyze of it on 50 fresh trials (the chapter 5 figures, summary.csv, thesis.csv: the
#      thesis's claims beside ours, the IR lesion), then the 4-slot, 8000-tick generalisation (Fig. 5.6 /
#      5.12), and 2 slots of FIG_STEPS ticks where the run's episodes are shorter (below);
#   4. swarm2d transfer of it to pymunk2d and pybullet3d (same seeds, kept fractions).
# Every step's output goes to OUT/<step>.log; wall and CPU times (GNU time) to OUT/<step>.time.
#
# Usage: tools/reproduce.sh CONFIG OUT [BUDGET] [-- extra evolve arguments, e.g. --set K=V -n 2]
#   tools/reproduce.sh communication runs/comm 2h -- -n 2 --set algorithm.population_size=200
# Environment: TRIALS (50), BACKENDS (numba2d,pymunk2d,pybullet3d), NCPU for the post-evaluations (2),
#   FIG_STEPS (4000): where the run's episodes are of another length, also analyze 2 slots of FIG_STEPS
#   ticks into OUT/analysis_FIG_STEPS (the thesis's figures of experiment 2 show 4000-tick episodes, its
#   text and the original's config evolve on 2000; docs/experiments.md); empty: skip.
set -u
if [ $# -lt 2 ]; then
  awk 'NR > 1 && /^#/ {print; next} NR > 1 {exit}' "$0"
  exit 2
fi
CONFIG=$1
OUT=$2
BUDGET=${3:-2h}
shift $(( $# >= 3 ? 3 : $# ))
[ "${1:-}" = "--" ] && shift
TRIALS=${TRIALS:-50}
BACKENDS=${BACKENDS:-numba2d,pymunk2d,pybullet3d}
NCPU=${NCPU:-2}
FIG_STEPS=${FIG_STEPS-4000}
mkdir -p "$OUT"
T=(/usr/bin/time -f "wall=%e s user=%U s sys=%S s (the main process; pool workers are not counted)")
log() { echo "[$(date -u +%H:%M:%S)] $*" | tee -a "$OUT/reproduce.log"; }
step() {  # step NAME command...: run it, log its exit code and time; stop on failure
  local name=$1
  shift
  log "$name: $*"
  "${T[@]}" -o "$OUT/$name.time" "$@" > "$OUT/$name.log" 2>&1
  local rc=$?
  log "  $name rc=$rc $(tail -n 1 "$OUT/$name.time")"
  if [ $rc -ne 0 ]; then
    tail -n 3 "$OUT/$name.log"
    exit $rc
  fi
}
RUN="$OUT/run"
if [ -f "$RUN/config.json" ]; then  # resume: the saved config holds the backend and every --set
  keep=()
  while [ $# -gt 0 ]; do
    case $1 in
      --set|--backend|--init-from) shift 2 ;;
      --set=*|--backend=*|--init-from=*) shift ;;
      *) keep+=("$1"); shift ;;
    esac
  done
  step evolve swarm2d evolve "$CONFIG" -r --out "$RUN" --max-time "$BUDGET" "${keep[@]}"
else
  step evolve swarm2d evolve "$CONFIG" --backend numba2d --out "$RUN" --max-time "$BUDGET" "$@"
fi
tail -n 1 "$OUT/evolve.log" | tee -a "$OUT/reproduce.log"
step select swarm2d select "$RUN" --trials "$TRIALS" -n "$NCPU"
G="$RUN/selected_genome.json"
step analyze swarm2d analyze "$G" --trials "$TRIALS" -n "$NCPU" --out "$OUT/analysis"
step analyze4 swarm2d analyze "$G" --trials "$TRIALS" -n "$NCPU" --slots 4 --steps 8000 --out "$OUT/analysis4"
steps=$(python -c "import json; print(json.load(open('$RUN/config.json'))['experiment']['algorithm']['evaluation_steps'])")
extra=""
if [ -n "$FIG_STEPS" ] && [ "$steps" != "$FIG_STEPS" ]; then  # the thesis's figures' episode length
  step analyze_fig swarm2d analyze "$G" --trials "$TRIALS" -n "$NCPU" --slots 2 --steps "$FIG_STEPS" \
    --out "$OUT/analysis_$FIG_STEPS"
  extra=", $OUT/analysis_$FIG_STEPS/index.md"
fi
step transfer swarm2d transfer "$G" --trials "$TRIALS" -n "$NCPU" --backends "$BACKENDS" --out "$OUT/transfer"
log "done: $OUT/analysis/index.md, $OUT/analysis4/index.md$extra, $OUT/transfer"
