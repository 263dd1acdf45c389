# Shared by the speed reports (sourced, not run): checks that the tools named by the caller are installed, builds the
# release binary, and sets B (gimcodec), C (the corpus meshes), W (a work folder removed on exit), ROUNDS and
# PER_ROUND. `timed CMD...` runs the commands in ROUNDS rounds of PER_ROUND runs each, one command after the other,
# so that a slow stretch of the machine falls on all of them, and prints each command's median in milliseconds.
# Usage: . reports/timing.sh NAME TOOL...
timing_name=$1
shift
for t in "$@"; do
  command -v "$t" > /dev/null || { echo "$timing_name: $t is not installed" >&2; exit 1; }
done
cargo build --release --quiet
B=${CARGO_TARGET_DIR:-$PWD/target}/release/gimcodec
C=$PWD/corpus/meshes
W=$(mktemp -d)
trap 'rm -rf "$W"' EXIT
ROUNDS=${ROUNDS:-8}
PER_ROUND=${PER_ROUND:-5}
# Medians of each of K commands' times over the rounds' JSON files: "cmd0 cmd1 …" in seconds.
medians() {
  local k=$1
  shift
  awk -v K="$k" '/"times": \[/ {inside = 1; j++; next}
       inside && /\]/ {inside = 0; next}
       inside {gsub(/[ ,]/, ""); print (j - 1) % K, $0}' "$@" |
    sort -k1,1n -k2,2g |
    awk -v K="$k" '{t[$1, n[$1]++] = $2} END {for (c = 0; c < K; c++) printf "%s ", t[c, int((n[c] - 1) / 2)]; print ""}'
}
timed() {
  rm -f "$W"/h*.json
  for k in $(seq "$ROUNDS"); do
    hyperfine -N -w 1 -r "$PER_ROUND" --export-json "$W/h$k.json" "$@" > /dev/null 2>&1
  done
  medians "$#" "$W"/h*.json | awk '{for (i = 1; i <= NF; i++) printf "%.1f ", $i * 1e3; print ""}'
}
