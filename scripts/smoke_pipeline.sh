#!/bin/bash
# The smoke pipeline (search, distill, eval, every experiment) with the code of TREE, its runs
# under OUT; compare two such trees with scripts/compare_runs.py. Usage:
#   scripts/smoke_pipeline.sh TREE OUT   (run it from outside TREE, e.g. cd /tmp)
set -e
TREE=$1; OUT=$2
export PYTHONPATH=$TREE
cd $TREE
rm -rf $OUT; mkdir -p $OUT
H="hympc-train"
$H search --config configs/smoke.yaml --set run.root=$OUT > $OUT/search.txt
S=$(ls -d $OUT/search/*)
$H distill --data $S --config configs/smoke.yaml --set run.root=$OUT > $OUT/distill.txt
D=$(ls -d $OUT/distill/*)
$H eval --policy $D/policy.pt --config configs/smoke.yaml --set run.root=$OUT --workers 1 > $OUT/eval.txt
for X in policies distance thrust multigate predictor; do
  $H eval --experiment $X --checkpoint $D/policy.pt --config configs/smoke.yaml --set run.root=$OUT --workers 1 > $OUT/x_$X.txt
done
$H eval --experiment levels --config configs/smoke.yaml --set run.root=$OUT --set "experiments.levels=[1]" --methods random,standard-mpc,best-constant --set experiments.levels_train_episodes=1 --episodes 2 --workers 1 > $OUT/x_levels.txt
echo done
