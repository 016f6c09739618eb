# shellcheck shell=bash
# What the launchers share (sourced by deploy/run_local.sh, deploy/run_hosts.sh and
# deploy/slurm/uavmec.sbatch; not run on its own): the shape of a run read from its effective
# config, the DDS profile by name, the peer list, and the report and figures after training.

# run_shape CONFIG: sets uavs, groups and algo from an effective config (uavmec_learner
# --print-config prints every field, so each is there); returns 1 if one is missing.
run_shape() {
  uavs=$(awk '/^ *num_uavs:/ {print $2; exit}' "$1")
  groups=$(awk '/^ *groups:/ {print $2; exit}' "$1")
  algo=$(awk '/^ *algorithm:/ {print tolower($2); exit}' "$1")
  [ -n "$uavs" ] && [ -n "$groups" ] && [ -n "$algo" ]
}

# peer_list ADDR...: the addresses as UAVMEC_DDS_PEERS wants them: comma-separated, each once, in
# order, without blanks (Cyclone takes the list verbatim: a blank would be part of an address).
peer_list() {
  local a out=""
  for a in "$@"; do
    a=${a// /}
    [ -n "$a" ] && [[ ",$out," != *",$a,"* ]] && out=${out:+$out,}$a
  done
  printf '%s' "$out"
}

# profile_path HERE NAME: the DDS profile file of NAME (lan, unicast, loopback, or a file's path).
profile_path() {
  case "$2" in
    lan) echo "$1/deploy/dds/lan.xml" ;;
    unicast) echo "$1/deploy/dds/unicast_peers.xml" ;;
    loopback) echo "$1/deploy/dds/loopback.xml" ;;
    *) echo "$2" ;;
  esac
}

# report_and_figures BIN LEARNER_DIR OUT ALGO TITLE [EVAL_EPISODES]: the evaluation report of the
# learner's latest checkpoint (OUT/report.json, OUT/trajectories.svg) and its learning curve
# (OUT/learning_curve.svg).
report_and_figures() {
  local bin=$1 learner_dir=$2 out=$3 algo=$4 title=$5 episodes=${6:-20}
  "$bin/uavmec_eval" --checkpoint "$learner_dir/latest.ckpt" --episodes "$episodes" \
    --out "$out/report.json" --plot "$out/trajectories.svg"
  "$bin/uavmec_plot" --metrics "$learner_dir/metrics.csv=$algo" --out "$out/learning_curve.svg" \
    --title "$title"
  echo "report: $out/report.json"
  echo "images: $out/learning_curve.svg $out/trajectories.svg"
}
