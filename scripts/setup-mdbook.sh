#!/usr/bin/env bash
# Sets up mdbook 0.5.4, which binds docs/ as a book (book.toml) for the test
# command's link check (scripts/check-book-links.py). It is built from
# crates.io with `cargo install --locked` (mdbook's own Cargo.lock) and
# without its default features (no `serve`, `watch` or search index: the
# check needs `mdbook build` only), so nothing is downloaded from anywhere
# but crates.io.
#
#   bash scripts/setup-mdbook.sh                  # installs or checks mdbook
#   eval "$(bash scripts/setup-mdbook.sh --env)"  # exports HRI_MDBOOK
#   "$HRI_MDBOOK" build && python3 scripts/check-book-links.py
#
# It installs into $HRI_MDBOOK_ROOT, by default ~/.cache/hri-fleet/mdbook
# (the binary is $ROOT/bin/mdbook); a second run finds it at that version and
# returns at once. The build has a target dir of its own under the same
# cache ($ROOT/build, removed once installed), never the project's. It took
# about 2 minutes on 2 cores here.
set -euo pipefail

ROOT="${HRI_MDBOOK_ROOT:-$HOME/.cache/hri-fleet/mdbook}"
PACKAGE="mdbook"
VERSION="0.5.4"
MDBOOK="$ROOT/bin/mdbook"

installed() {
  [ -x "$MDBOOK" ] && [ "$("$MDBOOK" --version 2>/dev/null)" = "mdbook v$VERSION" ]
}

source "$(dirname "$0")/pypi-venv.sh"
cached_tool "export HRI_MDBOOK=\"$MDBOOK\"" "$ROOT" "$@" && exit 0
command -v cargo >/dev/null 2>&1 || { echo "cargo is not on PATH: mdbook is built with cargo install" >&2; exit 1; }
echo "installing $PACKAGE $VERSION from crates.io into $ROOT (cargo install, about 2 minutes)" >&2
mkdir -p "$ROOT"
# --force: replace an mdbook of another version that an earlier run left there.
cargo install "$PACKAGE" --version "$VERSION" --no-default-features --locked --force \
  --root "$ROOT" --target-dir "$ROOT/build"
installed || { echo "$PACKAGE $VERSION did not install into $ROOT" >&2; exit 1; }
rm -rf "$ROOT/build"
"$MDBOOK" --version >&2
