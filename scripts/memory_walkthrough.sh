#!/usr/bin/env bash
# A walk-through of the memory service with the pam CLI (`make memory-walkthrough`).
# A real server process on loopback, a real SQLite file, the paper's memories.
set -euo pipefail
cd "$(dirname "$0")/.."
PAM=.venv/bin/pam
work=$(mktemp -d)
port=$(.venv/bin/python -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
addr=127.0.0.1:$port

step() { printf '\n\033[1m== %s\033[0m\n$ %s\n' "$1" "${*:2}"; "${@:2}"; }

$PAM serve memory --db "$work/memory.db" --addr "$addr" > "$work/server.log" 2>&1 &
server=$!
trap 'kill $server 2>/dev/null || true; wait $server 2>/dev/null || true; rm -rf "$work"' EXIT
for _ in $(seq 100); do $PAM memory --addr "$addr" list >/dev/null 2>&1 && break; sleep 0.1; done

step "Validate a memory file offline" $PAM memory validate examples/memories/fsm_day1.yaml
step "Store the day-1 FSM memory (as the reflector would)" \
  $PAM memory --addr "$addr" put alice fsm examples/memories/fsm_day1.yaml --author reflector --reason "day 1 build"
step "Store the day-5 memory as a new version" \
  $PAM memory --addr "$addr" put alice fsm examples/memories/fsm_day5.yaml --expect-version 1 --author reflector --reason "days 2-5"
step "A stale write is refused (someone else already wrote version 2)" \
  $PAM memory --addr "$addr" put alice fsm examples/memories/fsm_day1.yaml --expect-version 1 || true
step "What changed between the versions (the paper's Fig. 12)" $PAM memory --addr "$addr" diff alice fsm 1 2
step "The version history" $PAM memory --addr "$addr" history alice fsm
step "Roll back to version 1 (written as version 3)" $PAM memory --addr "$addr" rollback alice fsm 1
step "The latest version, as YAML" $PAM memory --addr "$addr" get alice fsm --format yaml
step "Every memory of every user" $PAM memory --addr "$addr" list
printf '\nThe memory service log is in %s (removed on exit).\n' "$work/server.log"
