#!/usr/bin/env bash
# End-to-end throughput of the distributed system against the in-process driver on the same work,
# in one run (a ratio measured side by side is what a noisy machine leaves meaningful).
#   deploy/bench_e2e.sh [--episodes N] [--algo A] [--groups "1 2 4"] [--repeat R] [--sync-lag L]
# For each G, R times in alternation: the local launcher (learner + expert + G x N workers over
# loopback DDS) and `uavmec_learner --inprocess --groups G` on the same config and episode count.
# The rate is agent steps (episodes x slots x UAVs) per second of training wall time (the
# learner's own clock, first to last update); the table gives the median wall time of each mode,
# the median of the R paired ratios, and the 60,000-episode wall time projected from the median.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
bin=$here/build/bin
episodes=2048 algo=ppo group_list="1 2 4" repeat=1 sync_lag=0
while [ $# -gt 0 ]; do
  case "$1" in
    --episodes) episodes=$2; shift 2 ;;
    --algo) algo=$2; shift 2 ;;
    --groups) group_list=$2; shift 2 ;;
    --repeat) repeat=$2; shift 2 ;;
    --sync-lag) sync_lag=$2; shift 2 ;;
    -h|--help) sed -n '2,9p' "$0"; exit 0 ;;
    *) echo "bench_e2e.sh: unknown argument $1" >&2; exit 2 ;;
  esac
done
out=$(mktemp -d /tmp/uavmec_bench.XXXX)
config=$here/deploy/configs/paper.pbtxt
slots=30 uavs=4
# shellcheck source=deploy/bench_lib.sh
. "$here/deploy/bench_lib.sh"
echo "algo $algo, $episodes episodes, sync_lag $sync_lag, $repeat run(s) of each mode per G, $(nproc) cores"
printf '%-7s %-10s %12s %16s %12s %18s\n' groups mode wall_s agent_steps/s dds/inproc "60k episodes (s)"
for g in $group_list; do
  walls_dds=() walls_inproc=() ratios=()
  for ((i = 0; i < repeat; i++)); do
    "$here/deploy/run_local.sh" --algo "$algo" --episodes "$episodes" --groups "$g" \
      --sync-lag "$sync_lag" --out "$out/dds_${g}_$i" > "$out/dds_${g}_$i.log" 2>&1
    "$bin/uavmec_learner" --inprocess --quiet --algo "$algo" --episodes "$episodes" --groups "$g" \
      --sync-lag "$sync_lag" --config "$config" --out "$out/inproc_${g}_$i" \
      > "$out/inproc_${g}_$i.log" 2>&1
    wd=$(last_wall "$out/dds_${g}_$i/metrics.csv")
    wi=$(last_wall "$out/inproc_${g}_$i/metrics.csv")
    walls_dds+=("$wd") walls_inproc+=("$wi")
    ratios+=("$(awk -v a="$wi" -v b="$wd" 'BEGIN {printf "%.3f", a / b}')")
  done
  wd=$(printf '%s\n' "${walls_dds[@]}" | median)
  wi=$(printf '%s\n' "${walls_inproc[@]}" | median)
  r=$(printf '%s\n' "${ratios[@]}" | median)
  awk -v g="$g" -v e="$episodes" -v s="$slots" -v u="$uavs" -v wd="$wd" -v wi="$wi" -v r="$r" 'BEGIN {
    rd = e * s * u / wd; ri = e * s * u / wi;
    printf "%-7s %-10s %12.2f %16.0f %12.2f %18.0f\n", g, "dds", wd, rd, r, 60000 * s * u / rd;
    printf "%-7s %-10s %12.2f %16.0f %12s %18.0f\n", g, "inprocess", wi, ri, "", 60000 * s * u / ri }'
  echo "        paired ratios: ${ratios[*]}"
done
echo "runs in $out"
