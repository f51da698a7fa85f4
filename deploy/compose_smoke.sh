#!/usr/bin/env bash
# `make compose-smoke`: the compose stack in containers through one simulated day
# (deploy/compose_smoke.py says what it checks). Needs a container engine: podman (with
# podman-compose, installed here into .venv-compose from PyPI when missing) or docker with
# its compose plugin and a running engine. Exit 0 passed, 1 a check failed, 3 no engine.
set -euo pipefail
cd "$(dirname "$0")/.."
VENV=${PAM_COMPOSE_VENV:-.venv-compose}

if command -v podman >/dev/null 2>&1; then
  engine=podman
elif command -v docker >/dev/null 2>&1 && docker info >/dev/null 2>&1; then
  engine=docker
else
  echo "compose-smoke: no container engine (podman, or docker with a running engine)" >&2
  exit 3
fi
if [ ! -x "$VENV/bin/python" ] || ! "$VENV/bin/python" -c 'import yaml' 2>/dev/null \
   || { [ "$engine" = podman ] && [ ! -x "$VENV/bin/podman-compose" ]; }; then
  echo "compose-smoke: installing podman-compose and PyYAML into $VENV"
  python3 -m venv "$VENV"
  "$VENV/bin/pip" install -q --disable-pip-version-check "podman-compose>=1.1,<2" pyyaml
fi
exec "$VENV/bin/python" deploy/compose_smoke.py --engine "$engine" "$@"
