#!/usr/bin/env bash
# `wl evaluate --method M` for every learned method, as a new user types it (issue 20): seed 1, 20
# repetitions, default world; prints a Markdown row per method. Run: bash studies/methods/method_table.sh
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
cd "${here%/studies/*}"  # the repository root, two folders above this script
ROW='import json, sys
d = json.loads(sys.stdin.read())
c = d["config"]
lo, hi = d["ci95"]
print("| %s | %.2f [%.2f, %.2f] | %s | %s |" % (d["method"], d["score_per_100"], lo, hi, c["weights_from"], c["learn_from"]))'
echo "| method | score [95% CI] | strengths from | settings from |"
echo "| --- | --- | --- | --- |"
for m in random q hierarchical q-table agent-hierarchy wq negotiated w-learning collective-happiness collective-unhappiness w-learning-full; do
  .venv/bin/wl evaluate --method "$m" --seed 1 --repeats 20 --json | .venv/bin/python -c "$ROW"
done
