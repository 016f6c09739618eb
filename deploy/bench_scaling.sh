#!/usr/bin/env bash
# How the cost grows with the fleet and the worker groups (docs/throughput.md, "How cost grows").
#   deploy/bench_scaling.sh [--uavs "4 9 16"] [--groups "1 2 4"] [--rounds R] [--algo A]
#                           [--sync-lag L] [--out DIR]
# N UAVs fly a sqrt(N) x sqrt(N) grid of the paper's cells (500 m squares with 25 SDs each: the
# paper scenario is N = 4), so every UAV's sub-area, observation and networks are the paper's and
# only the fleet grows. For each N and G: R update rounds (R x 16 x G episodes, default R = 12)
# trained in process and over loopback DDS (deploy/run_local.sh: learner, expert, G x N workers).
# One table row per (N, G):
#   - agent-steps/s (episodes x slots x N per second of the learner's training clock) in process
#     and over DDS, and their ratio;
#   - UDP datagrams and bytes per update round over DDS, counted from the first to the last
#     update: the DDS run is alone in a network namespace of its own (root), so its loopback
#     counters count nothing else; without root the whole machine's counters are used, and the
#     table says so;
#   - the learner's update time per sample (metrics.csv update_s summed, over the agent steps
#     learned on, in process), in microseconds.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
bin=${UAVMEC_BIN:-$here/build/bin}
uav_list="4 9 16" group_list="1 2 4" rounds=12 algo=ppo sync_lag=1 out=""
while [ $# -gt 0 ]; do
  case "$1" in
    --uavs) uav_list=$2; shift 2 ;;
    --groups) group_list=$2; shift 2 ;;
    --rounds) rounds=$2; shift 2 ;;
    --algo) algo=$2; shift 2 ;;
    --sync-lag) sync_lag=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    -h|--help) sed -n '2,16p' "$0"; exit 0 ;;
    *) echo "bench_scaling.sh: unknown argument $1 (see --help)" >&2; exit 2 ;;
  esac
done
die() { echo "bench_scaling.sh: $*" >&2; exit 2; }
[[ $rounds =~ ^[1-9][0-9]*$ ]] || die "--rounds must be a positive integer"
for n in $uav_list; do
  side=$(awk -v n="$n" 'BEGIN {s = int(sqrt(n) + 0.5); print (s * s == n) ? s : 0}')
  [ "$side" -gt 0 ] || die "--uavs: $n is not a square (the fleet flies a square grid)"
done
for b in uavmec_learner uavmec_worker uavmec_expert; do
  [ -x "$bin/$b" ] || die "$bin/$b missing: run 'bash deploy/setup.sh build' first"
done
# shellcheck source=deploy/bench_lib.sh
. "$here/deploy/bench_lib.sh"
out=${out:-$(mktemp -d /tmp/uavmec_bench_scaling.XXXX)}
mkdir -p "$out"
replicas=16 slots=30

# The DDS run's own network namespace (only its loopback), removed at exit.
netns="" counters="whole machine"
if [ "$(id -u)" = 0 ] && command -v ip > /dev/null && ip netns add "uavmec_scale_$$" 2> /dev/null; then
  netns=uavmec_scale_$$
  trap 'ip netns delete "$netns" 2> /dev/null || true' EXIT
  ip netns exec "$netns" ip link set lo up
  counters="the run's own namespace"
fi
in_ns() { if [ -n "$netns" ]; then ip netns exec "$netns" "$@"; else "$@"; fi; }
# udp_and_bytes: UDP datagrams sent and loopback bytes sent so far (in the run's namespace).
udp_and_bytes() {
  in_ns awk '/^Udp: [0-9]/ && !done {print $5; done = 1}' /proc/net/snmp | tr '\n' ' '
  in_ns awk -F'[: ]+' '$2 == "lo" {print $11}' /proc/net/dev
}

echo "algo $algo, $rounds update rounds of $replicas x G episodes, sync_lag $sync_lag, $(nproc) cores; datagrams and bytes: $counters"
printf '%-4s %-3s %16s %16s %10s %14s %14s %14s\n' N G "inproc steps/s" "dds steps/s" dds/inproc \
  datagrams/round kB/round "update us/sample"
for n in $uav_list; do
  side=$(awk -v n="$n" 'BEGIN {print int(sqrt(n) + 0.5)}')
  config=$out/n$n.pbtxt
  cat > "$config" <<EOF
# bench_scaling.sh: the paper scenario's cells, $side x $side of them.
scenario {
  area_m: $((side * 500))
  grid_rows: $side
  grid_cols: $side
  num_uavs: $n
  num_sds: $((n * 25))
  slots: $slots
  slot_s: 5
  altitude_m: 120
  max_flight_m: 150
  uav_cpu_hz: 2e10
}
run { name: "scale$n" replicas: $replicas }
EOF
  for g in $group_list; do
    episodes=$((rounds * replicas * g))
    tag=n${n}_g$g
    "$bin/uavmec_learner" --inprocess --quiet --algo "$algo" --episodes "$episodes" --groups "$g" \
      --sync-lag "$sync_lag" --config "$config" --out "$out/inproc_$tag" > "$out/inproc_$tag.log" 2>&1 ||
      die "the in-process run $tag failed; see $out/inproc_$tag.log"
    # The counters between the first and the last update: the rounds' traffic, without discovery
    # before the run and the shutdown after it.
    in_ns "$here/deploy/run_local.sh" --algo "$algo" --episodes "$episodes" --groups "$g" \
      --sync-lag "$sync_lag" --config "$config" --out "$out/dds_$tag" > "$out/dds_$tag.log" 2>&1 &
    launcher=$! first="" last=""
    while kill -0 "$launcher" 2> /dev/null; do
      rows=0
      [ -f "$out/dds_$tag/metrics.csv" ] && rows=$(($(wc -l < "$out/dds_$tag/metrics.csv") - 1))
      [ -z "$first" ] && [ "$rows" -ge 1 ] && first=$(udp_and_bytes) first_rows=$rows
      [ -z "$last" ] && [ "$rows" -ge "$rounds" ] && last=$(udp_and_bytes) last_rows=$rows
      sleep 0.05
    done
    wait "$launcher" || die "the DDS run $tag failed; see $out/dds_$tag.log"
    [ -n "$first" ] && [ -n "$last" ] && [ "$last_rows" -gt "$first_rows" ] ||
      die "the DDS run $tag had too few rounds to count its traffic (--rounds 3 at least)"
    read -r udp0 bytes0 <<< "$first"
    read -r udp1 bytes1 <<< "$last"
    counted=$((last_rows - first_rows))
    wi=$(last_wall "$out/inproc_$tag/metrics.csv")
    wd=$(last_wall "$out/dds_$tag/metrics.csv")
    update_us=$(awk -F, 'NR == 1 {for (i = 1; i <= NF; i++) {if ($i == "update_s") u = i; if ($i == "env_steps") s = i}; next}
                         {sum += $u; steps = $s} END {printf "%.2f", steps ? 1e6 * sum / steps : 0}' \
                "$out/inproc_$tag/metrics.csv")
    awk -v n="$n" -v g="$g" -v e="$episodes" -v s="$slots" -v wi="$wi" -v wd="$wd" -v r="$counted" \
        -v du="$((udp1 - udp0))" -v db="$((bytes1 - bytes0))" -v us="$update_us" 'BEGIN {
      ri = e * s * n / wi; rd = e * s * n / wd
      printf "%-4d %-3d %16.0f %16.0f %10.2f %14.0f %14.1f %14s\n", n, g, ri, rd, ri ? rd / ri : 0,
        du / r, db / r / 1000, us }'
  done
done
echo "runs in $out"
