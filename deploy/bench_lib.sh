# Helpers the bench scripts share (sourced, not run): the training wall time of a run and the
# median of a column of numbers.

# last_wall METRICS_CSV: the learner's training wall time (first to last update), metrics.csv's
# wall_s column in its last row.
last_wall() {
  local col
  col=$(head -n 1 "$1" | tr ',' '\n' | grep -n -x wall_s | cut -d: -f1)
  tail -n 1 "$1" | cut -d, -f"${col:?no wall_s column in $1}"
}

# median: the median of the numbers on stdin, one per line (the mean of the middle two for an
# even count).
median() {
  sort -g | awk '{v[NR] = $1} END {print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2}'
}
