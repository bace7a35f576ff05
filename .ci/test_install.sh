#!/usr/bin/env bash
# Build the wheel and install it into a fresh venv for each documented install line, without
# any requirements file, then run the README's Usage snippet (short budget) in each.
set -euo pipefail
cd "$(dirname "$0")/.."
root="$(pwd)"
PYTHON="${PYTHON:-python3}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
"$PYTHON" -m pip wheel . --no-deps -q -w "$work/dist"
wheel="$(ls "$work"/dist/sail_sb3-*.whl)"
torch_spec="$("$PYTHON" .ci/torch_spec.py)"
for extras in "" "box2d" "mujoco" "imitation,box2d" "video,minigrid"; do
  echo "== pip install \"sail-sb3${extras:+[$extras]}\" (the wheel, fresh venv) =="
  venv="$work/venv-${extras//,/-}"
  "$PYTHON" -m venv "$venv"
  "$venv/bin/pip" install -q "$torch_spec"
  if ! "$venv/bin/pip" install -q "${wheel}${extras:+[$extras]}"; then
    "$venv/bin/pip" install --dry-run --report - "${wheel}${extras:+[$extras]}" || true
    exit 1
  fi
  if ! (cd "$work" && OMP_NUM_THREADS=1 "$venv/bin/python" "$root/.ci/usage_smoke.py" "$extras"); then
    echo "pip's resolution for \"sail-sb3${extras:+[$extras]}\":"
    "$venv/bin/pip" freeze
    exit 1
  fi
done
echo "test-install: every documented install line works"
