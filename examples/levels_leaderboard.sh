#!/usr/bin/env bash
# The levels leaderboard of docs/BENCHMARK.md, end to end (SPEC section 11): for every level,
# RUNS_HYMPC runs of Algorithm 1's search and the distilled hyMPC networks, RUNS_PPO PPO agents
# and RUNS_SAC SAC agents, each run with its own training seed (seed = 0, 1, ...); the SB3 runs
# evaluate on validation seeds every EVAL_FREQ steps (the learning curves). Then every run is
# flown on validation seeds (eval.seed = 300000) to choose the run to ship
# ($SELECTED, scripts/select_runs.py), and `hympc-train eval --experiment
# levels` flies every level and method on the evaluation seeds (eval.seed = 100000), each run as
# `<method>@<run>`, aggregated over runs and levels in levels_aggregate.md.
#
# FIXED_BOARDS="RUN_DIR ...": levels runs that already flew the fixed methods (random, the
# constants, standard MPC, planner, decider, privileged) on the same evaluation seeds with the
# same code; the board then flies only hyMPC-Gaussian and the trained runs and merges them
# with those (scripts/aggregate_levels.py) into $BOARD. The same seeds and code give the same
# episodes, so the merged board is the one a single run would give.
#
#   bash examples/levels_leaderboard.sh            # full size (hours on 2 cores)
#   BUDGET=40 PPO_STEPS=1024 PPO_ENVS=2 SAC_STEPS=512 SAC_ENVS=2 EVAL_FREQ=512 EVAL_EPISODES=1 \
#       VAL_EPISODES=1 EPISODES=2 TRAIN_EPISODES=1 GAUSSIAN_EPISODES=1 LEVELS=1 RUNS_PPO=2 \
#       RUNS_SAC=1 RUNS_HYMPC=2 STATE=runs/try.state ARTIFACTS=runs/try_artifacts.yaml \
#       bash examples/levels_leaderboard.sh      # a quick try (minutes)
#
# Restartable: run the same command again after a kill (or a reboot) and it continues. Each
# step's run folder is recorded in $STATE as soon as the step prints it; a step whose output
# is complete is skipped, an interrupted search, PPO training or levels evaluation continues
# with its own --resume (nothing done is repeated; the results are those of an uninterrupted
# run), and an interrupted distillation (minutes) starts again. FRESH=1 starts from nothing.
# Every step writes its own run folder under runs/; the artefacts of each level are listed in
# runs/levels_artifacts.yaml, which the last command reads.
set -euo pipefail
shopt -s inherit_errexit  # a failing step stops the script, also inside $(...)
cd "$(dirname "$0")/.."
BUDGET=${BUDGET:-3000}          # Algorithm-1 samples per level (the paper's)
PPO_STEPS=${PPO_STEPS:-1000000} # PPO training steps per level (SPEC section 11)
PPO_ENVS=${PPO_ENVS:-64}        # PPO's envs, one native vector env
EPISODES=${EPISODES:-100}       # evaluation episodes per cell
TRAIN_EPISODES=${TRAIN_EPISODES:-20}  # training-seed episodes per constant (best constant)
GAUSSIAN_EPISODES=${GAUSSIAN_EPISODES:-20}  # evaluation episodes of hympc-gaussian
RUNS_PPO=${RUNS_PPO:-5}         # PPO training runs per level
RUNS_HYMPC=${RUNS_HYMPC:-3}     # search + distillation runs per level
RUNS_SAC=${RUNS_SAC:-3}         # SAC training runs per level
SAC_STEPS=${SAC_STEPS:-500000}  # SAC training steps per level (hympc_train/hyperparams/sac.yml)
SAC_ENVS=${SAC_ENVS:-64}        # SAC's envs, one native vector env
EVAL_FREQ=${EVAL_FREQ:-100000}  # SB3 runs: validation evaluation every this many steps
EVAL_EPISODES=${EVAL_EPISODES:-10}    # ... of this many episodes (the learning curves)
VAL_EPISODES=${VAL_EPISODES:-20}      # validation episodes per run that choose the shipped run
FIXED_BOARDS=${FIXED_BOARDS:-}  # levels runs with the fixed methods (see the top); empty: fly them
BOARD=${BOARD:-runs/levels_board}     # the merged board, with FIXED_BOARDS
SELECTED=${SELECTED:-runs/levels_selected.json}  # the runs chosen to ship
WORKERS=${WORKERS:-2}
LEVELS=${LEVELS:-"1 2 3 4"}
ARTIFACTS=${ARTIFACTS:-runs/levels_artifacts.yaml}
STATE=${STATE:-runs/levels_leaderboard.state}
mkdir -p runs
if [[ "${FRESH:-0}" == 1 ]]; then : > "$STATE"; fi
touch "$STATE"
# FIXED_BOARDS is kept in $STATE, so that a restart without it merges the same boards
if [[ -n "$FIXED_BOARDS" ]]; then
  if [[ "$(sed -n 's/^fixed_boards //p' "$STATE" | tail -n 1)" != "$FIXED_BOARDS" ]]; then
    echo "fixed_boards $FIXED_BOARDS" >> "$STATE"
  fi
else
  FIXED_BOARDS=$(sed -n 's/^fixed_boards //p' "$STATE" | tail -n 1)
fi

recorded() { sed -n "s/^$1 //p" "$STATE" | tail -n 1; }

# run KEY COMMAND...: the command's output to stderr, its run folder recorded under KEY as
# soon as it is printed; prints the folder
run() {
  local key=$1
  shift
  "$@" | while IFS= read -r line; do
    echo "$line" >&2
    if [[ "$line" == "run folder: "* ]]; then echo "$key ${line#run folder: }" >> "$STATE"; fi
  done
  recorded "$key"
}

# step KEY DONE_FILE RESUME_COMMAND... -- COMMAND...: the step's run folder, running it first
# unless it is complete (DONE_FILE in its folder); RESUME_COMMAND gets the folder appended
# (empty: start again)
step() {
  local key=$1 done_file=$2
  shift 2
  local resume=()
  while [[ $1 != -- ]]; do resume+=("$1"); shift; done
  shift
  local folder
  folder=$(recorded "$key")
  if [[ -n "$folder" && -f "$folder/$done_file" ]]; then
    echo "== $key: done in $folder" >&2
  elif [[ -n "$folder" && -d "$folder" && ${#resume[@]} -gt 0 ]]; then
    echo "== $key: continuing $folder" >&2
    run "$key" "${resume[@]}" "$folder" > /dev/null
  else
    echo "== $key" >&2
    run "$key" "$@" > /dev/null
  fi
  recorded "$key"
}

: > "$ARTIFACTS.tmp"
trained=()
for n in $LEVELS; do
  cfg=configs/levels/level$n.yaml
  id=$(sed -n 's/^level: //p' "$cfg")
  echo "$id:" >> "$ARTIFACTS.tmp"
  for ((r = 0; r < RUNS_HYMPC; r++)); do
    search=$(step "search${n}_$r" search_summary.json hympc-train search --resume -- \
      hympc-train search --config "$cfg" --workers "$WORKERS" --budget "$BUDGET" --set "seed=$r")
    distill=$(step "distill${n}_$r" policy.pt -- \
      hympc-train distill --data "$search" --config "$cfg" --set "seed=$r")
    echo "  hympc-nn@$r: $distill/policy.pt" >> "$ARTIFACTS.tmp"
  done
  for ((r = 0; r < RUNS_PPO; r++)); do
    bench=$(step "ppo${n}_$r" bench_summary.json hympc-train bench --resume -- \
      hympc-train bench --agent ppo --timesteps "$PPO_STEPS" --n-envs "$PPO_ENVS" --config "$cfg" \
      --workers "$WORKERS" --episodes 20 --eval-freq "$EVAL_FREQ" \
      --set "bench.eval_episodes=$EVAL_EPISODES" --set "seed=$r")
    echo "  ppo@$r: $bench/model.zip" >> "$ARTIFACTS.tmp"
  done
  for ((r = 0; r < RUNS_SAC; r++)); do
    bench=$(step "sac${n}_$r" bench_summary.json hympc-train bench --resume -- \
      hympc-train bench --agent sac --timesteps "$SAC_STEPS" --n-envs "$SAC_ENVS" --config "$cfg" \
      --workers "$WORKERS" --episodes 20 --eval-freq "$EVAL_FREQ" \
      --set "bench.eval_episodes=$EVAL_EPISODES" --set "seed=$r")
    echo "  sac@$r: $bench/model.zip" >> "$ARTIFACTS.tmp"
  done
done
for ((r = 0; r < RUNS_HYMPC; r++)); do trained+=("hympc-nn@$r"); done
for ((r = 0; r < RUNS_PPO; r++)); do trained+=("ppo@$r"); done
for ((r = 0; r < RUNS_SAC; r++)); do trained+=("sac@$r"); done
trained_list=$(IFS=,; echo "${trained[*]}")
mv "$ARTIFACTS.tmp" "$ARTIFACTS"
level_list="[${LEVELS// /, }]"

# every run on validation seeds, and the run of each level and method to ship
validation=$(step validation levels.md hympc-train eval --experiment levels --resume -- \
  hympc-train eval --experiment levels --config configs/paper.yaml --episodes "$VAL_EPISODES" \
  --workers "$WORKERS" --methods "$trained_list" --set "experiments.levels=$level_list" \
  --set "experiments.levels_artifacts=$ARTIFACTS" --set eval.seed=300000)
python scripts/select_runs.py "$validation" "$ARTIFACTS" "$SELECTED" >&2

fixed="random,best-constant,standard-mpc,planner,decider,privileged,"
if [[ -n "$FIXED_BOARDS" ]]; then fixed=""; fi
board=$(step levels levels.md hympc-train eval --experiment levels --resume -- \
  hympc-train eval --experiment levels --config configs/paper.yaml --episodes "$EPISODES" \
  --workers "$WORKERS" --methods "${fixed}hympc-gaussian,$trained_list" \
  --set "experiments.levels=$level_list" --set "experiments.levels_artifacts=$ARTIFACTS" \
  --set "experiments.levels_train_episodes=$TRAIN_EPISODES" \
  --set "experiments.levels_gaussian_episodes=$GAUSSIAN_EPISODES")
if [[ -n "$FIXED_BOARDS" ]]; then
  # shellcheck disable=SC2086  # FIXED_BOARDS is a list of folders
  python scripts/aggregate_levels.py "$BOARD" $FIXED_BOARDS "$board" --artifacts "$ARTIFACTS" \
    --drop hympc-nn,ppo,sac >&2  # the older boards' single-run rows
  echo "leaderboard: $board/levels.md (trained rows), over runs with the fixed methods: $BOARD/levels_aggregate.md"
else
  echo "leaderboard: $board/levels.md, over runs: $board/levels_aggregate.md"
fi
