#!/usr/bin/env bash
# One on-policy (DAgger) round for the learned checker: record the planner's
# questions in rearrangement episodes of every checker, label them with the
# simulator's ground truth, turn them into shards, and fine-tune the current
# model on them mixed with generated pairs. Every step leaves a marker in the
# round folder and is skipped when it is there, so the same command resumes
# a round that a stop cut short (training continues with --resume).
#
#   scripts/dagger_round.sh --round DIR [--model FILE] [--record-seed S]
#       [--record-scenes N] [--val-seed S] [--val-scenes N]
#       [--query-share F] [--train-minutes M] [--bin DIR]
#       [--choose-scenes N] [--threshold T] [--extra-copies KIND=N ...]
#
# The choosing set runs both models at the start model's operating points
# unless --threshold T is given.
#
# Scene seeds: record on seeds no decision uses (5001 on, see
# docs/benchmarks.md, "Choosing on one set, reporting on another"); the
# validation recordings come from their own seeds, apart from the training
# recordings, and choose the best epoch. Generated pairs: data/train-v6 and
# data/val-v6 (the shipped model's mix), made here when absent.
#
# The processes run from --bin (default: copies of build/ made at the first
# step into DIR/bin), so a rebuild of the tree mid-round changes nothing.
set -euo pipefail
cd "$(dirname "$0")/.."

ROUND=
MODEL=models/compact-v2/model.scnmodel
RECORD_SEED=5004
RECORD_SCENES=10
VAL_SEED=5001
VAL_SCENES=3
QUERY_SHARE=0.3
TRAIN_MINUTES=60
BIN=
CHOOSE_SEED=6001
CHOOSE_SCENES=0
THRESHOLD=
EXTRA_COPIES=()
ROBOT_MESHES=../shared/assets/franka_panda
while [ $# -gt 0 ]; do
  case "$1" in
    --round) ROUND="$2"; shift 2 ;;
    --model) MODEL="$2"; shift 2 ;;
    --record-seed) RECORD_SEED="$2"; shift 2 ;;
    --record-scenes) RECORD_SCENES="$2"; shift 2 ;;
    --val-seed) VAL_SEED="$2"; shift 2 ;;
    --val-scenes) VAL_SCENES="$2"; shift 2 ;;
    --query-share) QUERY_SHARE="$2"; shift 2 ;;
    --train-minutes) TRAIN_MINUTES="$2"; shift 2 ;;
    --bin) BIN="$2"; shift 2 ;;
    --choose-scenes) CHOOSE_SCENES="$2"; shift 2 ;;
    --threshold) THRESHOLD="$2"; shift 2 ;;
    --extra-copies) EXTRA_COPIES+=(--extra-copies "$2"); shift 2 ;;
    *) echo "unknown argument $1" >&2; exit 2 ;;
  esac
done
[ -n "$ROUND" ] || { echo "--round DIR is required" >&2; exit 2; }
mkdir -p "$ROUND"
ROUND=$(cd "$ROUND" && pwd)
log() { echo "[$(date -u +%H:%M:%S)] $*" | tee -a "$ROUND/round.log"; }
done_step() { [ -f "$ROUND/.done-$1" ]; }
mark() { touch "$ROUND/.done-$1"; }

if [ -z "$BIN" ]; then
  BIN="$ROUND/bin"
  if ! done_step bin; then
    mkdir -p "$BIN"
    cp build/server/scn_server build/sim_driver/scn_sim_driver build/planner/scn_planner \
       build/bench/rearrange/scn_bench_rearrange build/tools/scn/scn "$BIN/"
    mark bin
  fi
fi
SCN="$BIN/scn"
# The benchmark without its model: each call names the model it runs.
BENCH=("$BIN/scn_bench_rearrange" --server-bin "$BIN/scn_server"
       --driver-bin "$BIN/scn_sim_driver" --planner-bin "$BIN/scn_planner")
MESH_ARGS=()
[ -d "$ROBOT_MESHES" ] && MESH_ARGS=(--robot-meshes "$ROBOT_MESHES")

# 1. The generated half of the mix (the shipped model's training data).
if ! done_step generated; then
  [ -d data/train-v6 ] || { log "generating data/train-v6"; nice -n 19 "$SCN" generate \
      --out data/train-v6 --pairs 8192 --seed 91 --mix v6 "${MESH_ARGS[@]}" --threads 2; }
  [ -d data/val-v6 ] || { log "generating data/val-v6"; nice -n 19 "$SCN" generate \
      --out data/val-v6 --pairs 256 --seed 92 --mix v6 "${MESH_ARGS[@]}" --threads 2; }
  mark generated
fi

# 2. Episodes of every checker with recording and labels. One folder per
#    scene, so a stop loses at most the scene that was running.
record() {  # name seed scenes
  local name=$1 seed=$2 scenes=$3
  for ((s = 0; s < scenes; ++s)); do
    local k=$((seed + s))
    done_step "$name-$k" && continue
    log "recording $name scene seed $k"
    local tmp="$ROUND/$name/recording"
    rm -rf "$ROUND/$name/episodes/seed-$k" "$tmp"
    nice -n 19 "${BENCH[@]}" --model "$MODEL" --scenes 1 --seed "$k" \
      --methods learned/default,mc-fcl/default,mc-sdf-scene/default \
      --out "$ROUND/$name/episodes/seed-$k" --record-queries "$tmp" \
      > "$ROUND/$name/seed-$k.log" 2>&1
    # queries/<method>/seed-<k>: the per-question report groups by the
    # folder under its --in.
    for m in "$tmp"/*/; do
      m=$(basename "$m")
      mkdir -p "$ROUND/$name/queries/$m"
      rm -rf "$ROUND/$name/queries/$m/seed-$k"
      mv "$tmp/$m/scene-0" "$ROUND/$name/queries/$m/seed-$k"
    done
    rm -rf "$tmp"
    mark "$name-$k"
  done
}
mkdir -p "$ROUND/train" "$ROUND/val"
record train "$RECORD_SEED" "$RECORD_SCENES"
record val "$VAL_SEED" "$VAL_SCENES"

# 3. Labelled questions -> shards (train and validation apart). The
#    training shards may weight a question kind (--extra-copies KIND=N:
#    N more pairs of each pose question's items of that kind); validation
#    stays as recorded. The converter is copied when this step starts, as
#    the trainer is below, so a round recorded by an older build converts
#    with the current one.
SHARDER="$BIN/scn-shards"
[ "$BIN" = "$ROUND/bin" ] && ! done_step shards-train && cp build/tools/scn/scn "$SHARDER"
[ -x "$SHARDER" ] || SHARDER="$SCN"
for name in train val; do
  if ! done_step "shards-$name"; then
    log "shards from the $name recordings"
    rm -rf "$ROUND/$name/shards"
    extra=()
    [ "$name" = train ] && extra=("${EXTRA_COPIES[@]}")
    "$SHARDER" queries-to-shards --in "$ROUND/$name/queries" --out "$ROUND/$name/shards" "${extra[@]}"
    mark "shards-$name"
  fi
done

# 4. The per-question report of the checkers that were recorded.
if ! done_step report; then
  "$SCN" query-report --in "$ROUND/train/queries" --markdown "$ROUND/query-report.md" \
      --json "$ROUND/query-report.json"
  mark report
fi

# 5. Fine-tune: generated pairs with a share of recorded questions; the
#    validation recordings choose the epoch.
# The trainer is copied when this step starts (not with the others), so a
# round recorded by an older build trains with the current one.
TRAINER="$BIN/scn-train"
[ "$BIN" = "$ROUND/bin" ] && cp build/tools/scn/scn "$TRAINER"
[ -x "$TRAINER" ] || TRAINER="$SCN"
TRAIN=("$TRAINER" train --data data/train-v6 --queries "$ROUND/train/shards"
       --queries-share "$QUERY_SHARE" --val "$ROUND/val/shards" --val-pairs 256
       --out "$ROUND/run" --config compact --epochs 300 --pairs-per-epoch 500
       --batch-pairs 4 --lr 5e-4 --seed 7 --threads 2 --checkpoint-minutes 5
       --max-minutes "$TRAIN_MINUTES" --no-progress)
# --max-minutes ends a session's training at an epoch end; the marker says
# the round trained its share, so a rerun goes on to the choosing set (rm
# DIR/.done-train to train on).
if ! done_step train; then
  if [ -f "$ROUND/run/checkpoint.scnckpt" ]; then
    log "training (resumed)"
    nice -n 19 "${TRAIN[@]}" --resume 2>&1 | tee -a "$ROUND/train.log"
  else
    log "training from $MODEL"
    nice -n 19 "${TRAIN[@]}" --init-from "$MODEL" 2>&1 | tee -a "$ROUND/train.log"
  fi
  [ -f "$ROUND/run/best.scnmodel" ] && mark train
fi
log "trained: $ROUND/run/best.scnmodel"

# 6. The choosing set (docs/benchmarks.md, "Choosing on one set"): the
#    round's model against the one it started from, scene by scene, then
#    paired. Both run at the start model's operating points: the round's
#    model is stamped with its planner thresholds (DIR/run/choose.scnmodel),
#    so the comparison is of weights, not of thresholds. --threshold T runs
#    both at one threshold for every check instead.
if [ "$CHOOSE_SCENES" -gt 0 ]; then
  CANDIDATE="$ROUND/run/choose.scnmodel"
  if ! done_step stamp; then
    # The start model's operating points as store-model flags, read once.
    stamp=()
    while read -r flag value; do stamp+=("$flag" "$value"); done < <(
      "$SCN" model-info --model "$MODEL" | python3 -c '
import json, sys
d = json.load(sys.stdin)
print("--planner-threshold", d.get("planner_operating_point", {}).get("threshold", 0))
for q, t in d.get("planner_question_thresholds", {}).get("thresholds", {}).items():
    print("--planner-question-threshold", f"{q}={t}")')
    "$SCN" store-model --model "$ROUND/run/best.scnmodel" --out "$CANDIDATE" --storage float16 \
        "${stamp[@]}" \
        --planner-note "operating points copied from $(basename "$MODEL") for the choosing set"
    mark stamp
  fi
  threshold_args=()
  [ -n "$THRESHOLD" ] && threshold_args=(--thresholds "$THRESHOLD")
  choose() {  # name model
    local name=$1 model=$2
    for ((s = 0; s < CHOOSE_SCENES; ++s)); do
      local k=$((CHOOSE_SEED + s))
      done_step "choose-$name-$k" && continue
      log "choosing set: $name on seed $k"
      rm -rf "$ROUND/choose/$name/seed-$k"
      nice -n 19 "${BENCH[@]}" --model "$model" --scenes 1 --seed "$k" --methods learned/default \
        "${threshold_args[@]}" --out "$ROUND/choose/$name/seed-$k" \
        > "$ROUND/choose/$name-seed-$k.log" 2>&1
      mark "choose-$name-$k"
    done
  }
  mkdir -p "$ROUND/choose"
  choose start "$MODEL"
  choose round "$CANDIDATE"
  paired=() against=()
  for ((s = 0; s < CHOOSE_SCENES; ++s)); do
    k=$((CHOOSE_SEED + s))
    paired+=(--paired "$ROUND/choose/round/seed-$k/rearrange.json")
    against+=(--against "$ROUND/choose/start/seed-$k/rearrange.json")
  done
  "$BIN/scn_bench_rearrange" "${paired[@]}" "${against[@]}" | tee "$ROUND/choose/paired.md"
fi
log "round done"
