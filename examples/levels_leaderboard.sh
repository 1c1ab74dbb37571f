#!/usr/bin/env bash
# The levels leaderboard of docs/BENCHMARK.md, end to end (SPEC section 11): for every level,
# RUNS_HYMPC runs of Algorithm 1's search and the distilled hyMPC networks and RUNS_PPO PPO
# agents, each run with its own training seed (seed = 0, 1, ...; the evaluation seeds come from
# eval.seed = 100000), then `hympc-train eval --experiment levels` over every level and method
# on the evaluation seeds, each run as `<method>@<run>`, aggregated over runs and levels in
# levels_aggregate.md.
#
#   bash examples/levels_leaderboard.sh            # full size (hours on 2 cores)
#   BUDGET=40 PPO_STEPS=1024 PPO_ENVS=2 EPISODES=2 TRAIN_EPISODES=1 GAUSSIAN_EPISODES=1 LEVELS=1 \
#       RUNS_PPO=2 RUNS_HYMPC=2 STATE=runs/try.state ARTIFACTS=runs/try_artifacts.yaml \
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
WORKERS=${WORKERS:-2}
LEVELS=${LEVELS:-"1 2 3 4"}
ARTIFACTS=${ARTIFACTS:-runs/levels_artifacts.yaml}
STATE=${STATE:-runs/levels_leaderboard.state}
mkdir -p runs
if [[ "${FRESH:-0}" == 1 ]]; then : > "$STATE"; fi
touch "$STATE"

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
      --workers "$WORKERS" --episodes 20 --set "seed=$r")
    echo "  ppo@$r: $bench/model.zip" >> "$ARTIFACTS.tmp"
  done
done
for ((r = 0; r < RUNS_HYMPC; r++)); do trained+=("hympc-nn@$r"); done
for ((r = 0; r < RUNS_PPO; r++)); do trained+=("ppo@$r"); done
methods="random,best-constant,standard-mpc,planner,decider,privileged,hympc-gaussian$(printf ',%s' "${trained[@]}")"
mv "$ARTIFACTS.tmp" "$ARTIFACTS"

step levels levels.md hympc-train eval --experiment levels --resume -- \
  hympc-train eval --experiment levels --config configs/paper.yaml --episodes "$EPISODES" \
  --workers "$WORKERS" --methods "$methods" --set "experiments.levels=[${LEVELS// /, }]" \
  --set "experiments.levels_artifacts=$ARTIFACTS" \
  --set "experiments.levels_train_episodes=$TRAIN_EPISODES" \
  --set "experiments.levels_gaussian_episodes=$GAUSSIAN_EPISODES" > /dev/null
echo "leaderboard: $(recorded levels)/levels.md, over runs: $(recorded levels)/levels_aggregate.md"
