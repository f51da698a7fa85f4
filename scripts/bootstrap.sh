#!/usr/bin/env bash
# Idempotent virtual-environment bootstrap. Creates .venv with Python 3.12 and installs the
# core package, every service package and the extras named in PAM_EXTRAS. A stamp holds a
# hash of every pyproject.toml, so a second run with nothing changed returns in well under
# a second.
set -euo pipefail
cd "$(dirname "$0")/.."

VENV=${PAM_VENV:-.venv}
EXTRAS=${PAM_EXTRAS:-dev,sim,ml}

find_python() {
  for cand in "${PAM_PYTHON:-}" python3.12 /root/.pyenv/versions/3.12.1/bin/python3.12; do
    [ -n "$cand" ] || continue
    if command -v "$cand" >/dev/null 2>&1 && "$cand" -c 'import sys; sys.exit(sys.version_info[:2] != (3, 12))' 2>/dev/null; then
      command -v "$cand"; return 0
    fi
  done
  if command -v pyenv >/dev/null 2>&1; then
    local v; v=$(pyenv versions --bare | grep -E '^3\.12(\.|$)' | tail -n1 || true)
    if [ -n "$v" ]; then PYENV_VERSION=$v pyenv which python3.12; return 0; fi
  fi
  echo "bootstrap: Python 3.12 not found (set PAM_PYTHON=/path/to/python3.12)" >&2
  return 1
}

stamp_of() {
  { echo "$EXTRAS"; cat pyproject.toml services/*/pyproject.toml; } | sha256sum | cut -d' ' -f1
}

want=$(stamp_of)
if [ -x "$VENV/bin/python" ] && [ "$(cat "$VENV/.bootstrap-stamp" 2>/dev/null)" = "$want" ]; then
  exit 0
fi

if [ ! -x "$VENV/bin/python" ]; then
  py=$(find_python)
  echo "bootstrap: creating $VENV with $py"
  "$py" -m venv "$VENV"
fi

echo "bootstrap: installing pam[$EXTRAS] and the service packages (first run downloads torch, a few minutes)"
args=(-e ".[${EXTRAS}]")
for svc in services/*/; do
  [ -f "$svc/pyproject.toml" ] && args+=(-e "$svc")
done
"$VENV/bin/python" -m pip install --disable-pip-version-check -q "${args[@]}"
echo "$want" > "$VENV/.bootstrap-stamp"
echo "bootstrap: ready"
