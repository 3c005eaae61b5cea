#!/usr/bin/env bash
# Records the six static sequences of the paper's offline target study (Sec. IV, Table I):
# three soil resets (seeds 1-3; R1 and R2 level piles, R3 a central depression), each with its
# initial and a manually depressed surface, 26.4 s at the LiDAR's 6.7 Hz (177 maps each, 1062
# in all), then runs the study on them.
#   scripts/record-target-sequences.sh [DIR] [BUILD_DIR]   (defaults: target-sequences, build)
set -euo pipefail
dir=${1:-target-sequences}
build=${2:-build}
bin="$build/bin/autodig"
[ -x "$bin" ] || { echo "no $bin: build first (scripts/build.sh)" >&2; exit 1; }
mkdir -p "$dir"
rec() {  # name reset seed
  "$bin" record terrain --reset "$2" --surface initial --seed "$3" --seconds 26.4 \
    --name "$1 I" --out "$dir/${1}_1_initial.seq"
  "$bin" record terrain --reset "$2" --surface depressed --seed "$3" --seconds 26.4 \
    --name "$1 C" --out "$dir/${1}_2_depressed.seq"
}
rec R1 level 1
rec R2 level 2
rec R3 depression 3
"$bin" eval targets --sequences "$dir" --json "$dir/target_study.json" --plots "$dir"
