# The two commands a newcomer needs: `make demo` and `make test`. Both bootstrap .venv first.
VENV   ?= .venv
PY     := $(VENV)/bin/python
export MUJOCO_GL ?= egl
export HF_HUB_OFFLINE ?= 1
export TRANSFORMERS_OFFLINE ?= 1

.PHONY: bootstrap test lint demo memory-walkthrough proto bench clean compose-smoke

bootstrap:
	@./scripts/bootstrap.sh

# Two pytest workers (pytest-xdist), each file on one of them: the suite spends half its
# time in service tests that wait on other processes, so the two cores stay busy.
TEST_WORKERS ?= 2
test: bootstrap lint
	$(PY) -m pytest -q --durations=25 -n $(TEST_WORKERS) --dist loadfile

lint: bootstrap
	$(VENV)/bin/ruff check src services tests bench
	$(VENV)/bin/ruff format --check src services tests bench

# The main job: the whole stack as separate processes for five simulated days, then the
# paper's evaluation (Scenarios A and B, transfer both ways). Output in runs/demo/.
demo: bootstrap
	$(VENV)/bin/pam demo --out runs/demo

memory-walkthrough: bootstrap
	@./scripts/memory_walkthrough.sh

# Regenerate the committed protobuf/gRPC code from proto/ (tests fail when it is stale).
proto: bootstrap
	$(PY) -m pam.protogen

# deploy/compose.yaml for real: build the image, bring the CPU stack up in containers,
# one simulated day (the predictor killed mid-day), SIGTERM stop, teardown. Needs podman or
# a Docker engine; prints each step's time (deploy/compose_smoke.py).
compose-smoke:
	@./deploy/compose_smoke.sh

bench: bootstrap
	@for b in bench/*.py; do echo "== $$b"; $(PY) $$b || exit 1; done

clean:
	rm -rf $(VENV) .venv-compose .pytest_cache .ruff_cache
