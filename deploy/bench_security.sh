#!/usr/bin/env bash
# The cost of DDS Security end to end (docs/security.md): the local launcher plain, signed-only
# and encrypted, alternated in one command so that the machine's drift hits every mode alike.
#   deploy/bench_security.sh [--episodes N] [--algo A] [--groups G] [--repeat R] [--sync-lag L]
# R rounds of plain, signed, encrypted (default 3; 2,048 PPO episodes, G = 1). The wall time is
# the learner's own training clock (first to last update, metrics.csv's wall_s), so process start
# and the PKI handshakes before the first update are not in it; the table gives each mode's
# median wall time and agent-steps rate, and the median of the per-round ratios to plain. One PKI
# (made once, in the output folder) serves every secure run.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
episodes=2048 algo=ppo groups=1 repeat=3 sync_lag=0
while [ $# -gt 0 ]; do
  case "$1" in
    --episodes) episodes=$2; shift 2 ;;
    --algo) algo=$2; shift 2 ;;
    --groups) groups=$2; shift 2 ;;
    --repeat) repeat=$2; shift 2 ;;
    --sync-lag) sync_lag=$2; shift 2 ;;
    -h|--help) sed -n '2,9p' "$0"; exit 0 ;;
    *) echo "bench_security.sh: unknown argument $1" >&2; exit 2 ;;
  esac
done
out=$(mktemp -d /tmp/uavmec_bench_security.XXXX)
slots=30 uavs=4
modes=(plain signed encrypted)
flags_plain=() flags_signed=(--secure --signed --pki "$out/pki") flags_encrypted=(--secure --pki "$out/pki")
# shellcheck source=deploy/bench_lib.sh
. "$here/deploy/bench_lib.sh"
echo "algo $algo, $episodes episodes, $groups group(s), sync_lag $sync_lag, $repeat round(s) of plain/signed/encrypted, $(nproc) cores"
declare -A walls ratios
for ((i = 0; i < repeat; i++)); do
  for m in "${modes[@]}"; do
    eval "flags=(\${flags_$m[@]+\"\${flags_$m[@]}\"})"
    "$here/deploy/run_local.sh" --algo "$algo" --episodes "$episodes" --groups "$groups" \
      --sync-lag "$sync_lag" ${flags[@]+"${flags[@]}"} --out "$out/${m}_$i" > "$out/${m}_$i.log" 2>&1 ||
      { echo "bench_security.sh: the $m run failed; see $out/${m}_$i.log" >&2; exit 1; }
    w=$(last_wall "$out/${m}_$i/metrics.csv")
    walls[$m]="${walls[$m]:-} $w"
    echo "  round $i $m: ${w}s"
  done
  p=$(last_wall "$out/plain_$i/metrics.csv")
  for m in signed encrypted; do
    w=$(last_wall "$out/${m}_$i/metrics.csv")
    ratios[$m]="${ratios[$m]:-} $(awk -v a="$w" -v b="$p" 'BEGIN {printf "%.3f", a / b}')"
  done
done
printf '%-10s %10s %16s %16s %s\n' mode wall_s agent_steps/s "wall/plain" "per-round ratios"
for m in "${modes[@]}"; do
  w=$(printf '%s\n' ${walls[$m]} | median)
  if [ "$m" = plain ]; then r=1 list=""; else
    r=$(printf '%s\n' ${ratios[$m]} | median) list=${ratios[$m]}
  fi
  awk -v m="$m" -v w="$w" -v r="$r" -v l="$list" -v e="$episodes" -v s="$slots" -v u="$uavs" \
    'BEGIN {printf "%-10s %10.2f %16.0f %16.3f %s\n", m, w, e * s * u / w, r, l}'
done
echo "runs in $out"
