#!/usr/bin/env bash
# The levels leaderboard of docs/BENCHMARK.md, end to end: for every level, Algorithm 1's
# search and the distilled hyMPC networks, a PPO agent (100k steps), then
# `hympc-train eval --experiment levels` over every level and method on 100 evaluation seeds.
#
#   bash examples/levels_leaderboard.sh            # full size (hours on 2 cores)
#   BUDGET=40 PPO_STEPS=1024 EPISODES=2 TRAIN_EPISODES=1 GAUSSIAN_EPISODES=1 LEVELS=1 \
#       bash examples/levels_leaderboard.sh      # a quick try (minutes)
#
# Every step writes its own run folder under runs/; the artefacts of each level are listed in
# runs/levels_artifacts.yaml, which the last command reads. Rerunning repeats everything; an
# interrupted last step continues with
#   hympc-train eval --experiment levels --resume runs/eval/<its run> --episodes "$EPISODES" ...
set -euo pipefail
cd "$(dirname "$0")/.."
BUDGET=${BUDGET:-1500}          # Algorithm-1 samples per level (half the paper's 3000, for compute)
PPO_STEPS=${PPO_STEPS:-100000}  # PPO training steps per level
EPISODES=${EPISODES:-100}       # evaluation episodes per cell
TRAIN_EPISODES=${TRAIN_EPISODES:-20}  # training-seed episodes per constant (best constant)
GAUSSIAN_EPISODES=${GAUSSIAN_EPISODES:-20}  # evaluation episodes of hympc-gaussian
WORKERS=${WORKERS:-2}
LEVELS=${LEVELS:-"1 2 3 4"}
ARTIFACTS=runs/levels_artifacts.yaml
mkdir -p runs
: > "$ARTIFACTS"

folder_of() { sed -n 's/^run folder: //p' | tail -n 1; }

for n in $LEVELS; do
  cfg=configs/levels/level$n.yaml
  id=$(sed -n 's/^level: //p' "$cfg")
  echo "== level $n ($id)"
  search=$(hympc-train search --config "$cfg" --workers "$WORKERS" --budget "$BUDGET" | tee /dev/stderr | folder_of)
  distill=$(hympc-train distill --data "$search" --config "$cfg" | tee /dev/stderr | folder_of)
  bench=$(hympc-train bench --agent ppo --timesteps "$PPO_STEPS" --n-envs 2 --set bench.vec_env=subproc --config "$cfg" \
    --workers "$WORKERS" --episodes 20 | tee /dev/stderr | folder_of)
  {
    echo "$id:"
    echo "  hympc-nn: $distill/policy.pt"
    echo "  ppo: $bench/model.zip"
  } >> "$ARTIFACTS"
done

hympc-train eval --experiment levels --config configs/paper.yaml --episodes "$EPISODES" \
  --workers "$WORKERS" --set "experiments.levels=[${LEVELS// /, }]" \
  --set "experiments.levels_artifacts=$ARTIFACTS" \
  --set "experiments.levels_train_episodes=$TRAIN_EPISODES" \
  --set "experiments.levels_gaussian_episodes=$GAUSSIAN_EPISODES"
