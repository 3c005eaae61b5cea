#!/usr/bin/env bash
# The main job, from a fresh clone: install what is missing, build, train the RL Tracker with the
# paper's defaults (2M steps, PPO, 80 vectorized MuJoCo environments), then evaluate it on
# held-out random tasks, on the P01-P10 task file (in simulation, and on the STM32 emulator
# through the deployment binary, compared by `eval sim2real`) and on the Table II motion
# protocol, and run a five-scoop mission with it on the simulated site.
#
#   scripts/train-tracker.sh [OUT_DIR] [extra `autodig train tracker` options...]
#
# OUT_DIR defaults to runs/tracker-YYYYmmdd-HHMMSS; the seed is AUTODIG_SEED (default 0).
# Re-running with the same OUT_DIR continues an interrupted run from its last checkpoint.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${1:-runs/tracker-$(date +%Y%m%d-%H%M%S)}
[ $# -gt 0 ] && shift
scripts/setup.sh
scripts/build.sh > /tmp/autodig-build.log 2>&1 || { tail -40 /tmp/autodig-build.log; exit 1; }
BIN=build/bin/autodig
SEED=${AUTODIG_SEED:-0}
mkdir -p "$OUT"
echo "== seed $SEED"
if [ -f "$OUT/checkpoint.bin" ] && [ ! -f "$OUT/policy.bin" ]; then
  echo "== resuming $OUT from its checkpoint"
  "$BIN" train tracker --resume "$OUT" "$@"
elif [ ! -f "$OUT/policy.bin" ]; then
  echo "== training the RL Tracker into $OUT"
  "$BIN" train tracker --out "$OUT" --seed "$SEED" "$@"
fi
echo "== held-out random tasks (intermediate 40 cm, endpoint 25 cm)"
"$BIN" eval tracker --policy "$OUT/policy.bin" --episodes 200 --json "$OUT/eval_tracker.json"
echo "== held-out random tasks (intermediate 10 cm, endpoint 5 cm)"
"$BIN" eval tracker --policy "$OUT/policy.bin" --episodes 200 --tolerances 0.10 0.05 \
  --json "$OUT/eval_tracker_tight.json"
echo "== P01-P10 task file"
"$BIN" eval tracker --policy "$OUT/policy.bin" --tasks assets/tasks/p01_p10.yaml --json "$OUT/eval_p01_p10.json"
echo "== Table II: RL Tracker vs DLS"
"$BIN" eval motion --policy "$OUT/policy.bin" --json "$OUT/eval_motion.json" \
  --png "$OUT/table2.png" | tee "$OUT/eval_motion.txt"
echo "== P01-P10 on the STM32 emulator through the deployment binary, and the sim-to-real table"
LINK=$(mktemp -u /tmp/autodig-stm32-XXXXXX)
build/bin/autodig-emulator --link "$LINK" > "$OUT/emulator.log" 2>&1 &
EMU=$!
trap 'kill $EMU 2>/dev/null || true' EXIT
for _ in $(seq 50); do [ -e "$LINK" ] && break; sleep 0.1; done
build/bin/autodig-deploy tasks --port "$LINK" --policy "$OUT/policy.bin" \
  --tasks assets/tasks/p01_p10.yaml --json "$OUT/emulator_p01_p10.json" ||
  echo "(the emulator run stopped early; see above)"
kill $EMU 2>/dev/null || true
"$BIN" eval sim2real --sim "$OUT/eval_p01_p10.json" --real "$OUT/emulator_p01_p10.json" \
  --label-real emulator --png "$OUT/sim2real.png" --json "$OUT/sim2real.json" || true
echo "== a five-scoop mission with the tracker for approach and transport (simulated site)"
"$BIN" mission run --policy "$OUT/policy.bin" --json "$OUT/mission_run.json" \
  --png "$OUT/mission_pile.png" || echo "(the mission stopped early; see above)"
echo
echo "seed $SEED, Table II (RL Tracker | DLS | paper RL / DLS):"
grep -E "position success|tracking time|pitch change" "$OUT/eval_motion.txt" || true
echo
echo "results in $OUT:"
echo "  policy.bin (deployable policy), checkpoint.bin (resume), learning_curve.png, progress.csv,"
echo "  tracker_config.yaml (effective config), eval_tracker.json, eval_p01_p10.json, eval_motion.json,"
echo "  table2.png, emulator_p01_p10.json, sim2real.json, sim2real.png, mission_run.json,"
echo "  mission_pile.png"
