#!/usr/bin/env bash
# Trains and exports the shipped policies (models/) exactly as recorded in
# docs/RESULTS.md. Run from the repository root with the trainer's venv
# active (see trainer_export/README.md). One run at a time: on a 2-core
# machine two runs of 2 threads in parallel are each 2.5x slower (the
# one-thread recipes were run two at a time, one per core). The recipes are
# the recorded ones; a rerun is not bit-identical to a shipped run made
# while the field graph computed the boat mask with other rounding (the
# same function; docs/BENCHMARKS.md, decision latency).
#
#   scripts/train_models.sh [NAME...]     default: all
set -euo pipefail
cd "$(dirname "$0")/.."
MAP=maps/ypacarai_14x10
RUNS="${RUNS:-runs}"

# Every policy runs on the fully convolutional "field" trunk (IDQL with
# one such net per boat). The recipes differ from the paper's Table 2
# defaults (lr 1e-4, epsilon over 40 %, target copy every 100 episodes) to
# fit this project's CPU budget; docs/RESULTS.md says why and what it cost.
FIELD="--trunk field --filters 32 --conv-layers 4 --target-sync-episodes 10"
# The DDQL policies: every state the learner visits labelled
# with the fleet planner's moves (1000 iterations) and DQfD's large-margin
# loss at three times the TD loss's weight, legal moves only, the step
# size falling to 2e-5 (cosine), dilated convolutions, the checkpoint
# chosen on 300 evaluation episodes; one thread, capped at 30 minutes
# (docs/RESULTS.md).
LABELS="--gamma 0.8 --planner-labels 1000 --legal-moves --margin-weight 3 --lr-schedule cosine --lr-final 2e-5 --eval-episodes 300 --max-seconds 1800 --threads 1"
DILATED="--dilations 1,2,4,1"
# The paper's comparison on equal terms: DDQL, dueling
# and IDQL with the same field trunk (undilated), episodes, gamma and
# schedule, no planner labels (docs/RESULTS.md, "The paper's comparison").
# Its DDQL, cmp_ddql_nN, is written to RUNS only, not exported: ddql_nN is
# the labelled one.
EQUAL="--episodes 1000 --gamma 0.8 --legal-moves --lr-schedule cosine --lr-final 2e-5 --eval-episodes 300 --eval-every 100 --threads 1"
# The N = 4 continuation stages: ddql_n4's recipe with the
# learner's own move offered to the teacher, every 150 episodes' net kept.
N4_OFFER="--agents 4 --algorithm ddql $FIELD $DILATED $LABELS --planner-labels-carry --planner-labels-offer --graded-margin --threads 2 --max-seconds 3600 --eval-every 150 --keep-checkpoints"
# A deeper trunk for the N = 4 trials: five dilated layers
# (later flags win, so these override FIELD's and DILATED's).
DEEP="--conv-layers 5 --dilations 1,2,4,2,1"
declare -A ARGS=(
    # 2700 episodes on two threads, labelled by the carrying
    # teacher, each move's margin graded by the planner's objective, no
    # 30-minute cap (3987 s on the AMD EPYC of docs/BENCHMARKS.md).
    [ddql_n3]="--agents 3 --algorithm ddql --episodes 2700 $FIELD $DILATED $LABELS --planner-labels-carry --graded-margin --threads 2 --max-seconds 6000"
    [ddql_n1]="--agents 1 --algorithm ddql --episodes 1200 $FIELD $DILATED $LABELS"
    # Labelled by the carrying teacher, each move's margin
    # graded by the planner's objective; two threads, no 30-minute cap
    # (2147 s on the AMD EPYC of docs/BENCHMARKS.md).
    [ddql_n2]="--agents 2 --algorithm ddql --episodes 1800 $FIELD $DILATED $LABELS --planner-labels-carry --graded-margin --threads 2 --max-seconds 3000"
    # Labelled and graded as ddql_n2 (2892 s on the AMD EPYC
    # of docs/BENCHMARKS.md).
    [ddql_n4]="--agents 4 --algorithm ddql --episodes 1800 $FIELD $DILATED $LABELS --planner-labels-carry --graded-margin --threads 2 --max-seconds 3600"
    # The same with batteries (capped at 3000 s, which a run
    # sharing the cores reached at episode 1563; alone, at its 1.42 s per
    # episode, 1800 take about 2600 s on that machine).
    [ddql_n3_battery]="--agents 3 --algorithm ddql --batteries --episodes 1800 $FIELD $DILATED $LABELS --planner-labels-carry --graded-margin --threads 2 --max-seconds 3600"
    # ddql_n4 continued for 900 episodes (step size 1e-4,
    # epsilon from 0.2) with a teacher also offered the learner's own move
    # (--planner-labels-offer: the boat's decision, the planner beside its
    # network), every 150 episodes' net kept; exported as ddql_n4.
    [ddql_n4_offer]="$N4_OFFER --episodes 900 --init-from $RUNS/ddql_n4/best.pt --lr 1e-4 --epsilon-start 0.2"
    # Then 600 more (epsilon from 0.1) labelled at the boat's own budget,
    # 3000 iterations; then 600 more from its best at half the step size.
    # Each exported as ddql_n4.
    [ddql_n4_offer3000]="$N4_OFFER --episodes 600 --planner-labels 3000 --init-from $RUNS/ddql_n4_offer/best.pt --lr 1e-4 --epsilon-start 0.1"
    [ddql_n4_offer3000b]="$N4_OFFER --episodes 600 --planner-labels 3000 --init-from $RUNS/ddql_n4_offer3000/best.pt --lr 5e-5 --epsilon-start 0.1"
    # A trial not shipped: from ddql_n4_offer3000's best, 400
    # episodes labelled at 10 000 iterations (two environments, labelled
    # in parallel), every 80 episodes' net kept and the choice made on
    # 3000 seed-1 episodes; held out it was no better (docs/RESULTS.md).
    [try_ddql_n4_offer10k]="$N4_OFFER --episodes 400 --planner-labels 10000 --envs 2 --eval-every 80 --eval-episodes 3000 --init-from $RUNS/ddql_n4_offer3000/best.pt --lr 5e-5 --epsilon-start 0.1"
    # The training-cost recipe, ddql_n3's over 1400 episodes
    # inside the 30-minute cap, every 100 episodes' net kept (the run's own
    # choice, its best seed-1 evaluation, is the figure reported; the kept
    # nets show how the others fare held out, docs/RESULTS.md). Written
    # to RUNS only, not exported: the shipped ddql_n3 is the longer run.
    [cost_ddql_n3]="--agents 3 --algorithm ddql --episodes 1400 $FIELD $DILATED $LABELS --planner-labels-carry --graded-margin --threads 2 --eval-every 100 --keep-checkpoints"
)
# The N = 4 trials on a deeper trunk, not shipped: the shipped chain's
# stages with DEEP and their starting nets set (later flags win).
# First: ddql_n4's first stage, then one stage as ddql_n4_offer3000
# (the 1000-iteration stage between them left out). The choice was the
# second stage's best seed-1 evaluation, to be shipped only if it beat
# the shipped net on the held-out seed; it did not (the first stage's
# best, -0.26 held out; docs/RESULTS.md).
ARGS[try_ddql_n4_deep]="${ARGS[ddql_n4]} $DEEP --max-seconds 4200"
ARGS[try_ddql_n4_deep_offer3000]="${ARGS[ddql_n4_offer3000]} $DEEP --init-from $RUNS/try_ddql_n4_deep/best.pt --max-seconds 1800"
# Second: the chain's other two stages from try_ddql_n4_deep's best,
# as ddql_n4_offer then ddql_n4_offer3000. The choice was the last
# stage's best seed-1 evaluation, as for the shipped net, to be shipped
# only if it beat the shipped net on both held-out seeds, 11 and 31; it
# did not (the third stage's last net, -0.22 on seed 11, +0.12 on seed
# 31; docs/RESULTS.md).
ARGS[try_ddql_n4_deepchain_offer]="${ARGS[ddql_n4_offer]} $DEEP --init-from $RUNS/try_ddql_n4_deep/best.pt"
ARGS[try_ddql_n4_deepchain_offer3000]="${ARGS[ddql_n4_offer3000]} $DEEP --init-from $RUNS/try_ddql_n4_deepchain_offer/best.pt"
# A wider trunk (48 filters, five dilated layers) through the
# chain's two offered-teacher stages, started not by TD learning but from a
# net fitted to the planner's labels (1000 episodes that the ddql_n4 shipped
# until then plays, 36 epochs; `imitate`, below). The choice is the last
# stage's best seed-1 evaluation, to be shipped only if it beats the
# shipped net on both held-out seeds, 11 and 31 (docs/RESULTS.md).
W48="--filters 48 $DEEP"
declare -A FITS=(
    [try_ddql_n4_w48_bc]="--model models/ddql_n4.onnx $W48 --epochs 36 --threads 2"
)
ARGS[try_ddql_n4_w48_offer]="${ARGS[ddql_n4_offer]} $W48 --init-from $RUNS/try_ddql_n4_w48_bc/best.pt --max-seconds 2400"
ARGS[try_ddql_n4_w48_offer3000]="${ARGS[ddql_n4_offer3000]} $W48 --init-from $RUNS/try_ddql_n4_w48_offer/best.pt --max-seconds 2400"
for n in 1 2 3 4; do
    for algorithm in dueling idql ddql; do
        name="${algorithm}_n$n"
        [ "$algorithm" = ddql ] && name="cmp_ddql_n$n"
        ARGS[$name]="--agents $n --algorithm $algorithm $FIELD $EQUAL"
    done
done
COMMON="${COMMON:---threads 2 --seed 0 --lr 5e-4 --epsilon-fraction 0.3}"

names=("$@")
[ ${#names[@]} -gt 0 ] || names=(ddql_n1 ddql_n2 ddql_n3 ddql_n4 ddql_n4_offer ddql_n4_offer3000 ddql_n4_offer3000b ddql_n3_battery
    dueling_n1 dueling_n2 dueling_n3 dueling_n4 idql_n1 idql_n2 idql_n3 idql_n4)
for name in "${names[@]}"; do
    if [ -n "${FITS[$name]+set}" ]; then
        # shellcheck disable=SC2086
        python -m trainer_export imitate ${FITS[$name]} --run-out "$RUNS/$name"
        continue
    fi
    [ -n "${ARGS[$name]+set}" ] || { echo "train_models.sh: no recipe named $name" >&2; exit 2; }
    export_args=(--export models --name "${name%_offer*}")
    # Comparisons, cost measurements and trials are written to RUNS only.
    [[ $name == cmp_* || $name == cost_* || $name == try_* ]] && export_args=()
    # shellcheck disable=SC2086
    # A later --threads (in ARGS) wins over COMMON's.
    python -m trainer_export train --map-dir "$MAP" $COMMON ${ARGS[$name]} \
        --run-dir "$RUNS/$name" "${export_args[@]}" --no-progress
done
