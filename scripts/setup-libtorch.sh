#!/usr/bin/env bash
# Sets up libtorch for the learner's `tch` backend: a Python venv holding the
# PyPI wheel torch==2.13.0, whose libtorch is the one tch 0.26 is built for.
# Nothing is downloaded from anywhere but PyPI (no `download-libtorch`).
#
#   bash scripts/setup-libtorch.sh            # creates or checks the venv
#   eval "$(bash scripts/setup-libtorch.sh --env)"   # then: cargo build --features tch ...
#
# The venv is $HRI_TORCH_VENV, by default ~/.cache/hri-fleet/torch-venv; a
# second run finds it and returns at once. The wheel is ~4.7 GB installed
# and took ~4.5 minutes to install here.
set -euo pipefail

VENV="${HRI_TORCH_VENV:-$HOME/.cache/hri-fleet/torch-venv}"
PACKAGE="torch"
VERSION="2.13.0"

installed() {
  [ -x "$VENV/bin/python" ] &&
    "$VENV/bin/python" -c "import sys, torch; sys.exit(torch.__version__.split('+')[0] != '$VERSION')" 2>/dev/null
}

source "$(dirname "$0")/pypi-venv.sh"
pypi_venv "export LIBTORCH_USE_PYTORCH=1 PATH=\"$VENV/bin:\$PATH\"" "a few minutes, ~4.7 GB" "$@"
"$VENV/bin/python" -c "import torch; print('torch', torch.__version__, '| CUDA build:', torch.version.cuda, '| GPU visible:', torch.cuda.is_available())" >&2
