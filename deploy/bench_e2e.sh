#!/usr/bin/env bash
# End-to-end throughput of the distributed system against the in-process driver on the same work,
# in one run (a ratio measured side by side is what a noisy machine leaves meaningful).
#   deploy/bench_e2e.sh [--episodes N] [--algo A] [--groups "1 2 4"]
# For each G: the local launcher (learner + expert + G x N workers over loopback DDS) and
# `uavmec_learner --inprocess --groups G` on the same config and episode count. The rate is
# agent steps (episodes x slots x UAVs) per second of training wall time (the learner's own clock,
# first to last update), and a 60,000-episode run is projected from it.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
bin=$here/build/bin
episodes=2048 algo=ppo group_list="1 2 4"
while [ $# -gt 0 ]; do
  case "$1" in
    --episodes) episodes=$2; shift 2 ;;
    --algo) algo=$2; shift 2 ;;
    --groups) group_list=$2; shift 2 ;;
    *) echo "bench_e2e.sh: unknown argument $1" >&2; exit 2 ;;
  esac
done
out=$(mktemp -d /tmp/uavmec_bench.XXXX)
config=$here/deploy/configs/paper.pbtxt
slots=30 uavs=4
last_wall() { tail -n 1 "$1" | cut -d, -f5; }
printf '%-7s %-10s %12s %16s %12s %18s\n' groups mode wall_s agent_steps/s dds/inproc "60k episodes (s)"
for g in $group_list; do
  "$here/deploy/run_local.sh" --algo "$algo" --episodes "$episodes" --groups "$g" --out "$out/dds_$g" \
    > "$out/dds_$g.log" 2>&1
  "$bin/uavmec_learner" --inprocess --quiet --algo "$algo" --episodes "$episodes" --groups "$g" \
    --config "$config" --out "$out/inproc_$g" > "$out/inproc_$g.log" 2>&1
  wd=$(last_wall "$out/dds_$g/metrics.csv")
  wi=$(last_wall "$out/inproc_$g/metrics.csv")
  awk -v g="$g" -v e="$episodes" -v s="$slots" -v u="$uavs" -v wd="$wd" -v wi="$wi" 'BEGIN {
    rd = e * s * u / wd; ri = e * s * u / wi;
    printf "%-7s %-10s %12.2f %16.0f %12s %18.0f\n", g, "dds", wd, rd, sprintf("%.2f", rd / ri), 60000 * s * u / rd;
    printf "%-7s %-10s %12.2f %16.0f %12s %18.0f\n", g, "inprocess", wi, ri, "", 60000 * s * u / ri }'
done
echo "runs in $out"
