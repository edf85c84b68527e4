#!/usr/bin/env bash
# Runs the candle benchmark and the PyTorch twin back to back on this machine,
# so their ratio is measured in one run. Nothing else should be running.
#
#   bash learner/benches/compare.sh [PYTHON] [FRAME_SIZE] [MINIBATCHES]
#
# PYTHON: an interpreter with torch and numpy (default: .venv/bin/python,
# e.g. `python3 -m venv .venv && .venv/bin/pip install torch==2.13.0 numpy`).
set -euo pipefail
cd "$(dirname "$0")/../.."
python=${1:-.venv/bin/python}
size=${2:-198}
minibatches=${3:-40}

echo "== $(date -u +%FT%TZ) on $(nproc) cores: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)"
cargo bench -q -p hri-learner --bench training_step -- --frame-size "$size" --minibatches "$minibatches"
echo
"$python" learner/benches/pytorch_step.py --frame-size "$size" --minibatches "$minibatches"
