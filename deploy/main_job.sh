#!/usr/bin/env bash
# The main job on an already built tree: evaluates the Expert and the Random policy on the paper
# scenario and writes the reports and trajectory plots into the run folder.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
out=${1:-$here/runs/eval}
bin=$here/build/bin
mkdir -p "$out"
for policy in expert random; do
  "$bin/uavmec_eval" --policy "$policy" --config "$here/deploy/configs/paper.pbtxt" --episodes 20 \
    --out "$out/report_$policy.json" --plot "$out/trajectories_$policy.svg"
  echo
done
echo "reports and plots in $out"
