#!/bin/bash
# Fig. 6 points on the chain's Cooking data and representation (seed 0): DAF at 100/200 and Ours at 100 trajectories per layout
# (the chain's own models are the 300 points); about 30 min on 2 cores. Run from the repository root.
# ROOT: the chain's folder (default runs/reproduce-small); OUT: where models, trials and figures go (default runs/fig6).
set -e
source .venv/bin/activate
R=${ROOT:-runs/reproduce-small}
O=${OUT:-runs/fig6}
for spec in daf:100 daf:200 ours:100; do
  m=${spec%%:*}; n=${spec##*:}
  t0=$SECONDS
  gentp train transition --preset small --data $R/data/explore-cooking --method $m --seed 0 \
    --rep $R/train/rep-hybrid-s0 --per-layout $n --out $O/cooking-$m-p$n-s0
  echo "$m $n train $((SECONDS - t0)) s"; t0=$SECONDS
  gentp eval --task cooking --model $O/cooking-$m-p$n-s0 --objects seen --trials 10 --workers 2 \
    --time-limit 60 --partial --out $O/eval/cooking
  echo "$m $n eval $((SECONDS - t0)) s"
done
gentp report figures --results $R/eval --results $O/eval --out $O/figures
