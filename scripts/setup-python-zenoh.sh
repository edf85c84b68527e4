#!/usr/bin/env bash
# Sets up a Python venv with eclipse-zenoh from PyPI, the foreign client of
# the secure profile's attack test (tests/python/attack_secure_router.py).
# Nothing is downloaded from anywhere but PyPI.
#
#   bash scripts/setup-python-zenoh.sh                 # creates or checks the venv
#   eval "$(bash scripts/setup-python-zenoh.sh --env)"  # exports HRI_ZENOH_PYTHON
#
# The venv is $HRI_ZENOH_VENV, by default ~/.cache/hri-fleet/zenoh-venv; a
# second run finds it and returns at once. The version is the Zenoh of the
# workspace (Cargo.toml), so both sides speak the same protocol.
set -euo pipefail

VENV="${HRI_ZENOH_VENV:-$HOME/.cache/hri-fleet/zenoh-venv}"
PACKAGE="eclipse-zenoh"
VERSION="1.10.2"

installed() {
  [ -x "$VENV/bin/python" ] &&
    "$VENV/bin/python" -c "import sys, importlib.metadata as m; sys.exit(m.version('$PACKAGE') != '$VERSION')" 2>/dev/null
}

source "$(dirname "$0")/pypi-venv.sh"
pypi_venv "export HRI_ZENOH_PYTHON=\"$VENV/bin/python\"" "" "$@"
"$VENV/bin/python" -c "import zenoh, importlib.metadata as m; print('eclipse-zenoh', m.version('$PACKAGE'))" >&2
