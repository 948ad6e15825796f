#!/bin/bash
# Fig. 6 points on the chain's Cooking data and representation (seed 0): DAF at 100/200 and Ours at 100 trajectories per layout
# (the chain's own models are the 300 points); about 30 min on 2 cores. Run from the repository root.
set -e
source .venv/bin/activate
R=${ROOT:-runs/reproduce-small}
for spec in daf:100 daf:200 ours:100; do
  m=${spec%%:*}; n=${spec##*:}
  /usr/bin/time -f "$m $n train %e s" gentp train transition --preset small --data $R/data/explore-cooking --method $m --seed 0 \
    --rep $R/train/rep-hybrid-s0 --per-layout $n --out runs/fig6/cooking-$m-p$n-s0
  /usr/bin/time -f "$m $n eval %e s" gentp eval --task cooking --model runs/fig6/cooking-$m-p$n-s0 --objects seen --trials 10 --workers 2 \
    --time-limit 60 --partial --out runs/fig6/eval/cooking
done
gentp report figures --results $R/eval --results runs/fig6/eval --out runs/fig6/figures
