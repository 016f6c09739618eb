#!/usr/bin/env bash
# One process of a uavmec Slurm job, as a task of its role's srun step (deploy/slurm/uavmec.sbatch
# starts it; not for direct use):
#   role.sh NAME LOG PROGRAM ARGS...
# Appends a header to LOG ('== uavmec_slurm: NAME pid PID on node NODE (host HOST) at TIME', as
# run_hosts.sh's logs begin), sends the process's output there, sets UAVMEC_DDS_INTERFACE when the
# job did not (the interface this node reaches the other nodes' addresses of UAVMEC_DDS_PEERS
# by), and becomes PROGRAM (exec): the SIGTERM that scancel has slurmstepd send to each task then
# reaches the process itself, and the learner checkpoints.
set -euo pipefail
[ $# -ge 3 ] || { echo "usage: $0 NAME LOG PROGRAM ARGS..." >&2; exit 2; }
name=$1 log=$2
shift 2
node=${SLURMD_NODENAME:-$(uname -n)}
exec >> "$log" 2>&1
echo "== uavmec_slurm: $name pid $$ on node $node (host $(uname -n)) at $(date -u +%Y-%m-%dT%H:%M:%SZ)"
if [ -z "${UAVMEC_DDS_INTERFACE:-}" ] && [ -n "${UAVMEC_DDS_PEERS:-}" ]; then
  # The first peer address routed off this host decides; if every one is local (one node, or
  # several slurmd on one host), the peers are on loopback.
  iface=lo
  IFS=, read -r -a addrs <<< "$UAVMEC_DDS_PEERS"
  for a in "${addrs[@]}"; do
    route=$(ip -o route get "$a" 2>/dev/null || true)
    [ -n "$route" ] || { echo "role.sh: no route to peer $a from $node"; continue; }
    case "$route" in
      local*) ;;
      *) iface=$(sed -n 's/.* dev \([^ ]*\).*/\1/p' <<< "$route"); break ;;
    esac
  done
  export UAVMEC_DDS_INTERFACE=$iface
fi
echo "== uavmec_slurm: DDS peers ${UAVMEC_DDS_PEERS:-(none: multicast)} interface ${UAVMEC_DDS_INTERFACE:-(as the profile says)}"
exec "$@"
