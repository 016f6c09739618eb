#!/usr/bin/env bash
# The main job on an already built tree: a local DPPOIL training run on the paper scenario over the
# loopback DDS profile (deploy/run_local.sh: learner, expert generator and 4 rollout workers as
# separate processes), then the Random and Expert baselines on the same evaluation tasks for
# comparison. Arguments go to run_local.sh (e.g. --episodes 60000 for the paper's budget).
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
bin=${UAVMEC_BIN:-$here/build/bin}
out=$here/runs/main-$(date +%Y%m%d-%H%M%S)
"$here/deploy/run_local.sh" --out "$out" "$@"
echo
# The baselines are scored on the config the policy learned on (run_local.sh's effective config,
# whatever --config said), so that all three see the same scenario and tasks.
for policy in expert random; do
  "$bin/uavmec_eval" --policy "$policy" --config "$out/config.pbtxt" \
    --episodes 20 --out "$out/report_$policy.json" --plot "$out/trajectories_$policy.svg" | tail -n 9 |
    awk -v p="$policy" 'NR == 1 {print "baseline " p ":"} {print}' | grep -E 'baseline|offloads|extrinsic'
done
echo "run folder: $out"
