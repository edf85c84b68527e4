#!/usr/bin/env bash
# Runs the candle benchmark, the tch (libtorch) benchmark and the PyTorch twin
# back to back on this machine, so their ratios are measured in one run.
# Nothing else should be running.
#
#   bash learner/benches/compare.sh [PYTHON] [FRAME_SIZE] [MINIBATCHES]
#
# PYTHON: an interpreter with torch 2.13.0 and numpy (default: the venv of
# scripts/setup-libtorch.sh, which also gives tch its libtorch; numpy is
# installed into it when missing). Without that venv the tch run is skipped.
set -euo pipefail
cd "$(dirname "$0")/../.."
venv="${HRI_TORCH_VENV:-$HOME/.cache/hri-fleet/torch-venv}"
python=${1:-$venv/bin/python}
size=${2:-198}
minibatches=${3:-40}

echo "== $(date -u +%FT%TZ) on $(nproc) cores: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)"
echo "-- candle"
cargo bench -q -p hri-learner --bench training_step -- --frame-size "$size" --minibatches "$minibatches"
if env_line="$(HRI_TORCH_VENV="$venv" bash scripts/setup-libtorch.sh --env)" && eval "$env_line"; then
  echo "-- tch, NCHW (HRI_TCH_CHANNELS_LAST=0)"
  HRI_TCH_CHANNELS_LAST=0 cargo bench -q -p hri-learner --features tch --bench training_step -- --frame-size "$size" --minibatches "$minibatches" --backend tch
  echo "-- tch, channels-last (its CPU default)"
  cargo bench -q -p hri-learner --features tch --bench training_step -- --frame-size "$size" --minibatches "$minibatches" --backend tch
else
  echo "-- tch: skipped (no torch 2.13.0 venv at $venv)"
fi
echo "-- PyTorch"
"$python" -c 'import numpy' 2>/dev/null || "$python" -m pip install --quiet numpy
"$python" learner/benches/pytorch_step.py --frame-size "$size" --minibatches "$minibatches"
"$python" learner/benches/pytorch_step.py --frame-size "$size" --minibatches "$minibatches" --channels-last
