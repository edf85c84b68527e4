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
TORCH_VERSION="2.13.0"

has_torch() {
  [ -x "$VENV/bin/python" ] &&
    "$VENV/bin/python" -c "import sys, torch; sys.exit(torch.__version__.split('+')[0] != '$TORCH_VERSION')" 2>/dev/null
}

if [ "${1:-}" = "--env" ]; then
  has_torch || { echo "echo 'no torch $TORCH_VERSION in $VENV: run bash scripts/setup-libtorch.sh first' >&2; false"; exit 0; }
  echo "export LIBTORCH_USE_PYTORCH=1 PATH=\"$VENV/bin:\$PATH\""
  exit 0
fi

if has_torch; then
  echo "torch $TORCH_VERSION is already in $VENV" >&2
else
  python3 -c 'import venv' 2>/dev/null || { echo "python3 has no venv module; install it (Debian: apt-get install python3-venv)" >&2; exit 1; }
  echo "creating $VENV with torch==$TORCH_VERSION from PyPI (a few minutes, ~4.7 GB)" >&2
  rm -rf "$VENV"
  python3 -m venv "$VENV"
  "$VENV/bin/pip" install --quiet --disable-pip-version-check --no-cache-dir "torch==$TORCH_VERSION"
  has_torch || { echo "torch $TORCH_VERSION did not install into $VENV" >&2; exit 1; }
fi
"$VENV/bin/python" -c "import torch; print('torch', torch.__version__, '| CUDA build:', torch.version.cuda, '| GPU visible:', torch.cuda.is_available())" >&2
