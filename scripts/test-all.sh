#!/usr/bin/env bash
# The test command (README's second command; `.ci/run` runs exactly this).
# On a fresh machine it sets up everything the tests need, then runs every
# test, and ends with a summary of what ran:
#
#   - Debian packages, where missing and this runs as root: nftables and
#     iproute2 (the network-fault test), python3-venv, chromium and
#     chromium-driver (the monitor's page in a headless browser);
#   - venvs cached under ~/.cache/hri-fleet: eclipse-zenoh from PyPI (the
#     foreign-client test), robot/python with its test extras (its pytest and
#     the end-to-end robot tests), the torch==2.13.0 wheel (libtorch, for the
#     tch backend and its parity tests), cargo-deny;
#   - mdbook 0.5.4, built once by cargo install into ~/.cache/hri-fleet/mdbook
#     (docs/ as a book, book.toml);
#   - the build, the format check, the check that nothing points outside the
#     repository, the book (mdbook build, then every internal link of it and
#     of README.md checked: scripts/check-book-links.py), cargo deny;
#   - the Rust tests (`cargo test --workspace`), the robot package's pytest,
#     the libtorch backend's tests.
#
# No test passes by skipping: a test that misses something fails and names
# it. The one skip allowed is a machine that forbids network namespaces (no
# root, a sandbox): such a test says so, and the summary counts and names it.
# The target dir is cargo's (./target, which the README's first command
# builds too) unless CARGO_TARGET_DIR names another: CI's (.ci/run) is under
# ~/.cache/hri-fleet, kept across its clean clones.
set -euo pipefail
cd "$(dirname "$0")/.."

export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$PWD/target}"
export CARGO_TERM_COLOR=never
export CARGO_INCREMENTAL=0
CACHE="$HOME/.cache/hri-fleet"
mkdir -p "$CACHE"
logs=$(mktemp -d)
export HRI_SKIP_LOG="$logs/skips.txt"
: >"$HRI_SKIP_LOG"

start=$(date +%s)
step_start=$start
step() {
  local now
  now=$(date +%s)
  echo "== [$((now - start)) s] $*"
  step_start=$now
}
took() { echo "   ($(($(date +%s) - step_start)) s)"; }

echo "== toolchain: $(cargo --version), target dir $CARGO_TARGET_DIR"

# --- what the machine needs ------------------------------------------------
missing=()
command -v nft >/dev/null 2>&1 || missing+=(nftables)
command -v ip >/dev/null 2>&1 || missing+=(iproute2)
python3 -c 'import ensurepip, venv' >/dev/null 2>&1 || missing+=(python3-venv)
# The monitor's page is checked in a real headless browser (tests/integration/monitor.rs).
[ -x /usr/bin/chromium ] || missing+=(chromium)
[ -x /usr/bin/chromedriver ] || missing+=(chromium-driver)
if [ ${#missing[@]} -gt 0 ]; then
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
    step "Debian packages: ${missing[*]}"
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${missing[@]}" >/dev/null
    took
  else
    echo "missing Debian packages: ${missing[*]}: install them (apt-get install ${missing[*]})" >&2
    # Without root the network-fault test skips before it needs nft or ip (no
    # namespaces without root), so only python3-venv is needed for the rest.
    case " ${missing[*]} " in *" python3-venv "*) exit 1 ;; esac
  fi
fi

# --- checks that need no build -----------------------------------------------
step "no file points outside the repository"
# The repository's docs hold what its code relies on (docs/design.md).
if outside=$(grep -rnE '\.\./shared|PITFALLS\.md|DESIGN\.md|paper\.md|DESIGN [0-9]' --exclude-dir=.git --exclude-dir=.ci \
  --exclude-dir=vendor --exclude-dir=target --exclude-dir=runs . 2>/dev/null); then
  echo "$outside" >&2
  echo "these lines point at files outside the repository: say it here (docs/design.md) instead" >&2
  exit 1
fi

step "build (lib, bins, tests, examples, benches)"
cargo build --workspace --all-targets --locked
took

step "format check"
if ! rustfmt --version >/dev/null 2>&1; then
  # A check that cannot run fails, and says what to install.
  echo "FAILED: rustfmt is not installed with this toolchain; install it with: rustup component add rustfmt"
  exit 1
fi
cargo fmt --all -- --check

step "the book: mdbook build, internal links checked"
timeout 10m bash scripts/setup-mdbook.sh
eval "$(bash scripts/setup-mdbook.sh --env)"
"$HRI_MDBOOK" build -d "$CARGO_TARGET_DIR/book"
python3 scripts/check-book-links.py "$CARGO_TARGET_DIR/book"
took

step "supply chain: cargo deny (licences, bans, sources; deny.toml says why each exception)"
timeout 10m bash scripts/setup-cargo-deny.sh
eval "$(bash scripts/setup-cargo-deny.sh --env)"
if ! "$HRI_CARGO_DENY" --locked check licenses bans sources >"$logs/deny.txt" 2>&1; then
  cat "$logs/deny.txt"
  echo "cargo deny refused the dependency graph (above); deny.toml says what is allowed and why" >&2
  exit 1
fi
grep -E '^ *(bans|licenses|sources) ok' "$logs/deny.txt" || tail -n 3 "$logs/deny.txt"
# The RustSec advisory database is a git repository on GitHub: where it can
# be fetched the advisories are checked too, and must pass; where it cannot,
# the summary says so.
if "$HRI_CARGO_DENY" --locked fetch db >/dev/null 2>&1; then
  "$HRI_CARGO_DENY" --locked check advisories
  deny_summary="licences, bans, sources and advisories ok"
else
  deny_summary="licences, bans, sources ok; advisories NOT checked: the RustSec database (a git repository on GitHub) cannot be fetched from here"
  echo "$deny_summary"
fi
took

# --- venvs ---------------------------------------------------------------------
step "Python venv with eclipse-zenoh (the foreign-client test)"
export HRI_ZENOH_VENV="${HRI_ZENOH_VENV:-$CACHE/zenoh-venv}"
timeout 10m bash scripts/setup-python-zenoh.sh
eval "$(bash scripts/setup-python-zenoh.sh --env)"

step "the robot package (robot/python): pip install into a cached venv"
ROBOT_VENV="${HRI_ROBOT_VENV:-$CACHE/robot-venv}"
[ -x "$ROBOT_VENV/bin/python" ] || python3 -m venv "$ROBOT_VENV"
timeout 10m "$ROBOT_VENV/bin/pip" install --quiet --disable-pip-version-check "./robot/python[test]"
export HRI_ROBOT_PYTHON="$ROBOT_VENV/bin/python"
took

step "libtorch: the torch wheel in a cached venv"
export HRI_TORCH_VENV="${HRI_TORCH_VENV:-$CACHE/torch-venv}"
timeout 20m bash scripts/setup-libtorch.sh
took

# --- the tests -------------------------------------------------------------------
# Every suite runs, whatever an earlier one gave (cargo with --no-fail-fast),
# and the summary comes at the end; the script fails if any suite did.
failed_suites=()
suite() { # NAME LOG COMMAND...: runs COMMAND, its output shown and kept in LOG
  local name=$1 log=$2 rc
  shift 2
  set +e
  "$@" 2>&1 | tee "$log"
  rc=${PIPESTATUS[0]}
  set -e
  [ "$rc" = 0 ] || failed_suites+=("$name (exit $rc)")
}

step "Rust tests: cargo test --workspace"
suite "cargo test --workspace" "$logs/rust.txt" cargo test --workspace --locked --no-fail-fast
took

step "the robot package's tests: pytest"
suite "pytest (robot/python)" "$logs/pytest.txt" \
  bash -c 'root="$PWD"; cd "$1" && timeout 5m bin/python -m pytest -q -rs -p no:cacheprovider "$root/robot/python/tests"' _ "$ROBOT_VENV"
took

step "the libtorch tests (feature tch): the learner's backend module built with it, the candle/tch parity tests, the label probe's stronger reader"
# Without the learner's fleet side: the backend needs no Zenoh, and built
# alone with it the learner would compile Zenoh again with other tokio
# features (8 minutes on a fresh clone). The evaluation takes the learner
# without it too.
suite "cargo test --features tch" "$logs/tch.txt" bash -c \
  'eval "$(bash scripts/setup-libtorch.sh --env)" && timeout 30m cargo test -p hri-learner -p hri-evaluation --no-default-features --features hri-learner/tch,hri-evaluation/tch --locked --no-fail-fast --lib -- backend:: reader::'
took

# --- summary -------------------------------------------------------------------------
# cargo prints one "test result: ok. P passed; F failed; I ignored; ..." per test binary.
cargo_counts() {
  awk '/^test result:/ { for (i = 1; i <= NF; i++) { if ($(i+1) ~ /^passed/) p += $i; if ($(i+1) ~ /^failed/) f += $i; if ($(i+1) ~ /^ignored/) g += $i } }
       END { printf "%d %d %d\n", p, f, g }' "$1"
}
# pytest's last line: "15 passed, 1 skipped in 3.2s" (any of passed, failed, skipped, error).
# (Every function here prints a number and succeeds: under `set -e` a failing
# command substitution would end the script before its summary.)
pytest_count() {
  local last
  last=$(grep -E '[0-9]+ (passed|failed|skipped|errors?)' "$1" | tail -n 1) || true
  echo "$last" | awk -v w="$2" '{ for (i = 1; i < NF; i++) if ($(i + 1) ~ "^" w) n += $i } END { print n + 0 }'
}
read -r rust_pass rust_fail rust_ign < <(cargo_counts "$logs/rust.txt")
read -r tch_pass tch_fail tch_ign < <(cargo_counts "$logs/tch.txt")
py_pass=$(pytest_count "$logs/pytest.txt" passed)
py_fail=$(( $(pytest_count "$logs/pytest.txt" failed) + $(pytest_count "$logs/pytest.txt" error) ))
py_skip=$(pytest_count "$logs/pytest.txt" skipped)
# A test that skipped (the machine forbids what it does) returned, so cargo counts it as passed.
skips=$(grep -c . "$HRI_SKIP_LOG" || true)

echo
echo "== summary ($(($(date +%s) - start)) s in all)"
echo "Rust tests (cargo test --workspace): $rust_pass passed (of which $skips skipped, named below), $rust_fail failed, $rust_ign ignored"
echo "robot package (pytest):              $py_pass passed, $py_fail failed, $py_skip skipped"
echo "libtorch tests (feature tch):        $tch_pass passed, $tch_fail failed, $tch_ign ignored"
echo "supply chain (cargo deny):           $deny_summary"
echo "skipped because the machine forbids it: $((skips + py_skip))"
sed 's/^/  - /' "$HRI_SKIP_LOG"
[ "$py_skip" = 0 ] || grep -E '^SKIPPED' "$logs/pytest.txt" | sed 's/^/  - /' || true
[ "$rust_ign" = 0 ] && [ "$tch_ign" = 0 ] || failed_suites+=("ignored tests: a test that does not run is not a pass")
[ $((rust_fail + py_fail + tch_fail)) = 0 ] || failed_suites+=("failed tests (above)")
# The tch suite runs the tests under learner/src/backend/ by a filter; a
# filter that matched fewer (a module renamed, say) would pass with nothing run.
tch_expected=$(grep -rho '#\[test\]' learner/src/backend | wc -l)
[ "$tch_pass" -ge "$tch_expected" ] ||
  failed_suites+=("the tch suite ran $tch_pass of the $tch_expected tests under learner/src/backend/")
for f in "${failed_suites[@]}"; do echo "FAILED: $f"; done
total_skip=$((skips + py_skip))
echo "tests: $((rust_pass - skips + py_pass + tch_pass)) passed, $((rust_fail + py_fail + tch_fail)) failed, $total_skip skipped"
[ ${#failed_suites[@]} = 0 ]
