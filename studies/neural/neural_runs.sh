#!/usr/bin/env bash
# The runs behind the table of net settings in docs/neural.md: each method's paper recipe
# (w-learning-full: the paper's strengths), paper scale, seed 1, the paper's protocol.
# Usage: bash studies/neural/neural_runs.sh   (about 4 minutes on 2 cores)
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
cd "${here%/studies/*}"  # the repository root, two folders above this script
WL=${WL:-.venv/bin/wl}
row() {  # method, then --set arguments
  local method=$1; shift
  local sets=() ; for s in "$@"; do sets+=(--set "learn.$s"); done
  score=$($WL evaluate --recipe "recipes/found/$method.toml" --seed 1 "${sets[@]}" --json | python3 -c 'import json, sys; d = json.load(sys.stdin); low, high = d["ci95"]; print("%.1f [%.1f, %.1f]" % (d["score_per_100"], low, high))')
  echo "| $method | $* | $score |"
}
echo "| method | settings | score per 100 steps [95% CI] |"
echo "| --- | --- | --- |"
row q activation=\"tanh\" net_lr=0.02 net_init=0.1 epsilon=0.2
row q activation=\"tanh\" net_lr=0.005 net_init=0.1 epsilon=0.2
row q activation=\"tanh\" net_lr=0.001 net_init=0.1 epsilon=0.5
row q activation=\"relu\" net_lr=0.002 net_init=0.1 epsilon=0.5
row q activation=\"relu\" net_lr=0.005 net_init=0.3 epsilon=0.5
row hierarchical activation=\"tanh\" net_lr=0.02 net_init=0.1 epsilon=0.2
row hierarchical activation=\"relu\" net_lr=0.005 net_init=0.3 epsilon=0.5
row w-learning-full activation=\"tanh\" net_lr=0.02 net_init=0.1
row w-learning-full activation=\"relu\" net_lr=0.005 net_init=0.3
