#!/usr/bin/env bash
# The weights hashes of fixed runs, to show that a change computes the same bits:
#   deploy/weights_hashes.sh [--bin DIR] [--out DIR] [--episodes N] [--dds-episodes M]
# One in-process run of each algorithm (N episodes, default 4,000, the paper scenario, seed 3) and
# one sync DDS run each of DPPOIL and PPO (M episodes, default 256: learner, expert, 4 workers on
# the loopback profile) beside the in-process run of the same budget, which it must equal. Prints
# "name hash" lines; run it with the binaries before and after a change and diff the two outputs.
# The DDS lines also say how many slots fell back on a late peer position (0, or the run is off
# the reproducible path and its hash proves nothing).
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
bin=$here/build/bin out="" episodes=4000 dds_episodes=256
while [ $# -gt 0 ]; do
  case "$1" in
    --bin) bin=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --episodes) episodes=$2; shift 2 ;;
    --dds-episodes) dds_episodes=$2; shift 2 ;;
    -h|--help) sed -n '2,9p' "$0"; exit 0 ;;
    *) echo "weights_hashes.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
for b in uavmec_learner uavmec_worker uavmec_expert uavmec_checkpoint_hash; do
  [ -x "$bin/$b" ] || { echo "weights_hashes.sh: $bin/$b missing" >&2; exit 2; }
done
out=${out:-$(mktemp -d /tmp/uavmec_hashes.XXXX)}
mkdir -p "$out"
config=$here/deploy/configs/paper.pbtxt
export CYCLONEDDS_URI=file://$here/deploy/dds/loopback.xml
hash_of() { "$bin/uavmec_checkpoint_hash" "$1/latest.ckpt"; }
inprocess() {  # inprocess ALGO EPISODES DIR
  "$bin/uavmec_learner" --inprocess --quiet --config "$config" --algo "$1" --episodes "$2" \
    --seed 3 --out "$3" > "$3.log" 2>&1 || { echo "weights_hashes.sh: see $3.log" >&2; exit 2; }
}
for a in ppo dppoil mappo ddpg maddpg; do
  inprocess "$a" "$episodes" "$out/inprocess_$a"
  echo "inprocess_$a $(hash_of "$out/inprocess_$a")"
done
domain=$((100 + $$ % 100))
for a in dppoil ppo; do
  d=$out/dds_$a run=hashes-$a-$$
  mkdir -p "$d"
  "$bin/uavmec_learner" --config "$config" --algo "$a" --episodes "$dds_episodes" --seed 3 \
    --run "$run" --domain "$domain" --out "$d/run" --quiet > "$d/learner.log" 2>&1 &
  learner=$!
  [ "$a" = dppoil ] && "$bin/uavmec_expert" --config "$config" --seed 3 --run "$run" \
    --domain "$domain" > "$d/expert.log" 2>&1 &
  for u in 0 1 2 3; do
    "$bin/uavmec_worker" --uav "$u" --group 0 --config "$config" --seed 3 --run "$run" \
      --domain "$domain" --quiet > "$d/worker_$u.log" 2>&1 &
  done
  wait "$learner" || { echo "weights_hashes.sh: the DDS learner failed; see $d/learner.log" >&2; exit 2; }
  wait
  inprocess "$a" "$dds_episodes" "$d/inprocess"
  fallback=$(grep -o '"fallback_slots":[0-9]*' "$d/run/learner_summary.json" | head -1 | cut -d: -f2)
  echo "dds_$a $(hash_of "$d/run") (fallback slots ${fallback:-?})"
  echo "dds_${a}_inprocess $(hash_of "$d/inprocess")"
done
echo "runs in $out" >&2
