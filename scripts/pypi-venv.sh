# Sourced by the setup scripts: one package from PyPI in a venv of its own,
# created on the first run and found at once on the next. Nothing is
# downloaded from anywhere but PyPI.
#
# The caller sets VENV, PACKAGE and VERSION (and ONLY_BINARY=yes for the
# wheel or nothing, never a build from source), defines `installed` (true
# when $VENV holds $PACKAGE at $VERSION), and calls
#   pypi_venv ENV_LINE NOTE "$@"
# With --env it prints ENV_LINE for `eval` (or a line that fails, saying
# what to run) and exits; otherwise it creates the venv when it must
# (NOTE says how long that takes) and returns.

# Shared with setup-mdbook.sh: with --env, prints ENV_LINE (or a line that
# fails, saying what to run) and exits; returns 0 when $PACKAGE $VERSION is
# already in WHERE, 1 when the caller must install it.
cached_tool() {
  local env_line=$1 where=$2
  shift 2
  if [ "${1:-}" = "--env" ]; then
    installed || { echo "echo 'no $PACKAGE $VERSION in $where: run bash $0 first' >&2; false"; exit 0; }
    echo "$env_line"
    exit 0
  fi
  if installed; then
    echo "$PACKAGE $VERSION is already in $where" >&2
    return 0
  fi
  return 1
}

pypi_venv() {
  local env_line=$1 note=$2
  shift 2
  cached_tool "$env_line" "$VENV" "$@" && return
  python3 -c 'import venv' 2>/dev/null || { echo "python3 has no venv module; install it (Debian: apt-get install python3-venv)" >&2; exit 1; }
  echo "creating $VENV with $PACKAGE==$VERSION from PyPI${note:+ ($note)}" >&2
  rm -rf "$VENV"
  python3 -m venv "$VENV"
  local pip=("$VENV/bin/pip" install --quiet --disable-pip-version-check --no-cache-dir)
  [ "${ONLY_BINARY:-}" = yes ] && pip+=(--only-binary :all:)
  "${pip[@]}" "$PACKAGE==$VERSION"
  installed || { echo "$PACKAGE $VERSION did not install into $VENV" >&2; exit 1; }
}
