#!/usr/bin/env bash
# The levels leaderboard of docs/BENCHMARK.md, end to end (SPEC section 11): `hympc-train
# leaderboard` (hympc_train/leaderboard.py; `hympc-train leaderboard --help` lists its options).
# For every level: 3 hyMPC runs (Algorithm 1's search of 3000 samples, its distillation and
# the distillation's validation curve), 5 PPO runs of 1M steps and 3 SAC runs of 500k steps on
# one native vector env of 64, run k trained with seed k, the training runs side by side on the
# worker pool (--workers, or
# --backend ray); then every run flown on validation seeds to choose the run to ship, and the
# board on the evaluation seeds, aggregated over runs and levels.
#
#   bash examples/levels_leaderboard.sh          # full size (about a day on 2 cores)
#   bash examples/levels_leaderboard.sh --state runs/try.state --levels 1 --runs-hympc 1 \
#       --runs-ppo 1 --runs-sac 1 --budget 40 --ppo-steps 1024 --sac-steps 512 --envs 2 \
#       --eval-freq 512 --eval-episodes 1 --val-episodes 1 --episodes 1 --train-episodes 1 \
#       --gaussian-episodes 0 --curve-points 2        # a quick try (4 min)
#
# Restartable: run the same command again (the options may be left out: the plan is kept next
# to the state file) and it continues where it was killed. On machines that do not keep runs/,
# `hympc-train leaderboard --pack DIR` / `--unpack DIR` carry it (scripts/leaderboard_session.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
exec hympc-train leaderboard "$@"
