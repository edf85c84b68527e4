#!/usr/bin/env bash
# Runs the candle benchmark, the tch (libtorch) benchmark and the PyTorch twin
# back to back on this machine, so their ratios are measured in one run, and
# prints the ratios at the end. Nothing else should be running.
#
#   bash learner/benches/compare.sh [PYTHON] [FRAME_SIZE] [MINIBATCHES]
#   HRI_BENCH_EPISODE_REPLAYS=2 bash learner/benches/compare.sh   # also a learning phase, each side
#
# PYTHON: an interpreter with torch 2.13.0 and numpy (default: the venv of
# scripts/setup-libtorch.sh, which also gives tch its libtorch; numpy is
# installed into it when missing). Without that venv the tch run is skipped.
# HRI_BENCH_PROFILE: the cargo profile (default `bench`, release-based; `dev`
# reuses the test command's build, optimised too, with debug assertions and
# overflow checks in this workspace's own code).
# HRI_BENCH_EPISODE_REPLAYS: when set, the episode benchmark too (tch
# channels-last, with and without the target values computed once a phase,
# against PyTorch's plain loop in both layouts): that many of the paper's
# minibuffers of 2,000 (10 is the paper's whole episode).
set -euo pipefail
cd "$(dirname "$0")/../.."
venv="${HRI_TORCH_VENV:-$HOME/.cache/hri-fleet/torch-venv}"
python=${1:-$venv/bin/python}
size=${2:-198}
minibatches=${3:-40}
profile=${HRI_BENCH_PROFILE:-bench}
replays=${HRI_BENCH_EPISODE_REPLAYS:-}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT

echo "== $(date -u +%FT%TZ) on $(nproc) cores: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)"
echo "== commit $(git rev-parse --short HEAD 2>/dev/null || echo unknown)$(git diff --quiet 2>/dev/null || echo ' (with uncommitted changes)'), cargo profile $profile"
flags=$(grep -m1 '^flags' /proc/cpuinfo | tr ' ' '\n' | grep -xE 'avx2|fma|avx512f|avx512bw|avx512vl|avx512_vnni|avx512_bf16|amx_bf16|amx_tile' | xargs)
echo "== CPU flags that pick kernels: ${flags:-none of avx2, fma, avx512*}"
bench() { # NAME FEATURES BENCH-ARGS...: one run of the Rust bench, its output kept as $out/NAME
  local name=$1 features=$2
  shift 2
  # shellcheck disable=SC2086 # FEATURES is empty or "--features tch"
  cargo bench -q --profile "$profile" -p hri-learner $features --bench training_step -- \
    --frame-size "$size" "${bench_args[@]}" "$@" | tee "$out/$name"
}
bench_args=(--minibatches "$minibatches")
echo "-- candle"
bench candle ""
have_tch=no
if env_line="$(HRI_TORCH_VENV="$venv" bash scripts/setup-libtorch.sh --env)" && eval "$env_line"; then
  have_tch=yes
  echo "-- tch, NCHW (HRI_TCH_CHANNELS_LAST=0)"
  HRI_TCH_CHANNELS_LAST=0 bench tch-nchw "--features tch" --backend tch
  echo "-- tch, channels-last (its CPU default)"
  bench tch-cl "--features tch" --backend tch
else
  echo "-- tch: skipped (no torch 2.13.0 venv at $venv)"
fi
echo "-- PyTorch"
"$python" -c 'import numpy' 2>/dev/null || "$python" -m pip install --quiet numpy
"$python" learner/benches/pytorch_step.py --frame-size "$size" --minibatches "$minibatches" | tee "$out/torch-nchw"
"$python" learner/benches/pytorch_step.py --frame-size "$size" --minibatches "$minibatches" --channels-last | tee "$out/torch-cl"
if [ -n "$replays" ] && [ "$have_tch" = yes ]; then
  bench_args=(--episode --replays "$replays" --inference-runs 20)
  echo "-- episode: tch, channels-last, target values once a phase"
  bench ep-tch "--features tch" --backend tch
  echo "-- episode: tch, channels-last, plain targets (every minibatch)"
  bench_args+=(--plain-targets)
  bench ep-tch-plain "--features tch" --backend tch
  echo "-- episode: PyTorch, the plain loop, NCHW and channels_last"
  "$python" learner/benches/pytorch_step.py --frame-size "$size" --episode --replays "$replays" | tee "$out/ep-torch-nchw"
  "$python" learner/benches/pytorch_step.py --frame-size "$size" --episode --replays "$replays" --channels-last | tee "$out/ep-torch-cl"
fi

# --- ratios, from the lines printed above ---------------------------------------------
tps() { [ -f "$out/$1" ] && awk '/^training/ { print $2 }' "$out/$1" || echo ""; }
p99() { [ -f "$out/$1" ] && sed -n 's/^inference (fused).*p99 \([0-9.]*\) ms.*/\1/p' "$out/$1" || echo ""; }
best=$(printf '%s\n%s\n' "$(tps torch-nchw)" "$(tps torch-cl)" | sort -g | tail -n 1)
echo
echo "== ratios (training transitions/s against PyTorch's best layout in this run, $best/s)"
for name in candle tch-nchw tch-cl torch-nchw torch-cl; do
  t=$(tps "$name")
  [ -n "$t" ] && awk -v n="$name" -v t="$t" -v b="$best" -v p="$(p99 "$name")" \
    'BEGIN { printf "%-11s %7.1f transitions/s  %5.2fx   inference p99 %s ms\n", n, t, t / b, p }'
done
if [ -n "$replays" ] && [ -f "$out/ep-tch" ]; then
  ep=$(tps ep-tch) plain=$(tps ep-tch-plain) tn=$(tps ep-torch-nchw) tc=$(tps ep-torch-cl)
  awk -v e="$ep" -v p="$plain" -v n="$tn" -v c="$tc" 'BEGIN { b = n > c ? n : c
    printf "episode: tch %.1f/s, tch plain targets %.1f/s, PyTorch NCHW %.1f/s, channels_last %.1f/s: %.2fx PyTorch'"'"'s best, %.2fx the plain targets\n", e, p, n, c, e / b, e / p }'
fi
