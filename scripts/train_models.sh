#!/usr/bin/env bash
# Trains and exports the shipped policies (models/) exactly as recorded in
# docs/RESULTS.md. Run from the repository root with the trainer's venv
# active (see trainer_export/README.md). One run at a time: on a 2-core
# machine two runs in parallel are each 2.5x slower. The recipes are the
# recorded ones; a rerun is not bit-identical to the shipped runs made
# before session 6, whose field graph computed the boat mask with other
# rounding (the same function; docs/BENCHMARKS.md, decision latency).
#
#   scripts/train_models.sh [NAME...]     default: all
set -euo pipefail
cd "$(dirname "$0")/.."
MAP=maps/ypacarai_14x10
RUNS="${RUNS:-runs}"

# The DDQL and dueling policies run on the fully convolutional "field"
# trunk; IDQL keeps the paper's dense trunk (session-2 settings), as the
# comparison. They differ from the paper's Table 2 defaults (lr 1e-4,
# epsilon over 40 %, target copy every 100 episodes) to fit this project's
# CPU budget; docs/RESULTS.md says why and what it cost.
FIELD="--trunk field --filters 32 --conv-layers 4 --target-sync-episodes 10"
# Session 5: a shorter horizon and half the episodes played by the rollout
# planner (demonstrations in the replay memory; docs/RESULTS.md).
DEMO="--gamma 0.8 --demo-fraction 0.5"
# Session 8: every state the learner visits labelled with the fleet
# planner's moves (1000 iterations) and DQfD's large-margin loss beside
# the TD loss; capped at 30 minutes (docs/RESULTS.md).
declare -A ARGS=(
    [ddql_n3]="--agents 3 --algorithm ddql --episodes 3000 $FIELD --gamma 0.8 --planner-labels 1000 --max-seconds 1800"
    [ddql_n1]="--agents 1 --algorithm ddql --episodes 1500 $FIELD"
    [ddql_n2]="--agents 2 --algorithm ddql --episodes 2000 $FIELD $DEMO --demo-samples 128"
    [ddql_n4]="--agents 4 --algorithm ddql --episodes 3000 $FIELD --gamma 0.8"
    [ddql_n3_battery]="--agents 3 --algorithm ddql --batteries --episodes 1500 $FIELD"
    [dueling_n3]="--agents 3 --algorithm dueling --episodes 1500 $FIELD"
    [dueling_n1]="--agents 1 --algorithm dueling --episodes 1500 $FIELD"
    [idql_n3]="--agents 3 --algorithm idql --episodes 1000 --hidden 256 --target-sync-episodes 50"
)
COMMON="${COMMON:---threads 2 --seed 0 --lr 5e-4 --epsilon-fraction 0.3}"

names=("$@")
[ ${#names[@]} -gt 0 ] || names=(ddql_n3 ddql_n1 ddql_n2 ddql_n4 ddql_n3_battery dueling_n3 dueling_n1 idql_n3)
for name in "${names[@]}"; do
    # shellcheck disable=SC2086
    python -m trainer_export train --map-dir "$MAP" ${ARGS[$name]} $COMMON \
        --run-dir "$RUNS/$name" --export models --name "$name" --no-progress
done
