#!/usr/bin/env bash
# The control of round 6 (issue 33), declared on 2026-12-24 (session 27) before its runs.
# Mode inherit needs the source's networks, and the shipped 3DBall source normalises its
# observations (normalize: true), while every other 3DBallHard config (the fork's) has it off.
# Normalisation alone speeds single up on this stand-in (docs/results/3dball/README.md, "The
# fork's own 3DBallHard config as Single"), so inherit is compared with single normalising too:
# trainer_configs/3DBallHard_single.yaml with normalize: true, nothing else changed, run with
# mlagents-learn as a grid run is (same seed flag), curves written as the grid writes them.
#   bash docs/results/3dball/screen/run_singlenorm.sh RESULTS_DIR STEPS SEED [SEED ...]
# Round 6: STEPS 100000, seeds 0 1 (curves to docs/results/3dball/screen/runs); the 5-seed grid:
# STEPS 300000, seeds 10-14 (CURVES=docs/results/3dball/reuse/runs).
set -euo pipefail
results=${1:?usage: run_singlenorm.sh RESULTS_DIR STEPS SEED [SEED ...]}
steps=${2:?usage: run_singlenorm.sh RESULTS_DIR STEPS SEED [SEED ...]}
shift 2
curves=${CURVES:-docs/results/3dball/screen/runs}
summary=${SUMMARY_FREQ:-4000}
bin=${BIN:-.venv/bin}
mkdir -p "$results"
config="$results/3DBallHard_singlenorm.yaml"
sed -e 's/normalize: false/normalize: true/' -e "s/^    max_steps: 300000/    max_steps: $steps/" \
    -e "s/^    summary_freq: 12000/    summary_freq: $summary/" \
    trainer_configs/3DBallHard_single.yaml > "$config"
grep -q "normalize: true" "$config" && grep -q "max_steps: $steps" "$config"
for seed in "$@"; do
    run="3DBallHard-singlenorm-s$seed"
    if [ -f "$results/$run/3DBallHard.onnx" ]; then echo "$run: done, skipped"; continue; fi
    "$bin/mlagents-learn" "$config" --env=envs/3DBallHard --run-id="$run" --seed="$seed" \
        --no-graphics --results-dir="$results" --base-port "${BASE_PORT:-7300}" --force \
        > "$results/$run.log" 2>&1
    "$bin/python" - "$results/$run" "$curves/$run.csv" <<'PY'
import sys
from pathlib import Path
from mlagents_modelreg.research.report import read_run, write_curve_file
(curve,) = read_run(Path(sys.argv[1]))
write_curve_file(Path(sys.argv[2]), curve, by_episode=False)
print(f"{sys.argv[2]}: {len(curve.xs)} points")
PY
done
