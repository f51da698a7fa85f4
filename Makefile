# The two commands a newcomer needs: `make demo` and `make test`. Both bootstrap .venv first.
VENV   ?= .venv
PY     := $(VENV)/bin/python
export MUJOCO_GL ?= egl
export HF_HUB_OFFLINE ?= 1
export TRANSFORMERS_OFFLINE ?= 1

.PHONY: bootstrap test lint demo proto bench clean

bootstrap:
	@./scripts/bootstrap.sh

test: bootstrap lint
	$(PY) -m pytest -q

lint: bootstrap
	$(VENV)/bin/ruff check src services tests bench
	$(VENV)/bin/ruff format --check src services tests bench

demo: bootstrap
	@./scripts/demo.sh

# Regenerate the committed protobuf/gRPC code from proto/ (tests fail when it is stale).
proto: bootstrap
	$(PY) -m pam.protogen

bench: bootstrap
	$(PY) bench/memory_latency.py

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache
