# syntax=docker/dockerfile:1
# One image for every PAM service; the container's command picks the service
# (`pam serve NAME ...`, see compose.yaml). Why one parameterised image and not one per
# service: the services are thin shells over the same library (src/pam), so they share
# all of their dependencies; one image is built once, every container runs the same
# version of the wire contract, and a fix ships to all services together. The one service
# with different dependencies (the executor with a LeRobot policy: lerobot pins numpy and
# opencv below the versions the rest uses) gets its own target, `executor-lerobot`.
#   docker build -f deploy/Dockerfile -t pam:latest .
#   docker build -f deploy/Dockerfile --target executor-lerobot -t pam-executor-lerobot .
#   docker build -f deploy/Dockerfile --build-arg BASE=localhost/pam-base:3.12 ...  # offline
#
# BASE: any Debian-based image with CPython 3.12 as `python` (python:3.12-slim, or the one
# deploy/make_base.sh makes from Debian's packages where no image registry is reachable).
# EXTRAS: what the CPU stack imports on its default path: `sim` (MuJoCo, OpenCV, Pinocchio
# for robot_sim, camera, executor) and `embed` (sentence embeddings: the embedded
# predictor and reflector load torch). LeRobot is only in `executor-lerobot`.
ARG BASE=python:3.12-slim
FROM ${BASE} AS base
ARG EXTRAS=sim,embed
# Every layer of ours carries this label, so that deploy/compose_smoke.py can remove the
# untagged images an earlier build left (each dependency change leaves a ~7 GB layer).
LABEL org.pam.project=pam
ENV PYTHONUNBUFFERED=1 PIP_DISABLE_PIP_VERSION_CHECK=1 PIP_ROOT_USER_ACTION=ignore \
    MUJOCO_GL=egl HF_HUB_OFFLINE=1 TRANSFORMERS_OFFLINE=1
# EGL for headless MuJoCo renders (robot_sim), with Mesa's software renderer for a machine
# without a GPU; OpenMP and quadmath, which Pinocchio's wheels (the executor's arm) link
# against without shipping them. Nothing else is needed at runtime.
RUN apt-get update \
    && apt-get install -y --no-install-recommends libegl1 libgles2 libgl1 libglib2.0-0 \
       libgl1-mesa-dri libgomp1 libquadmath0 \
    && rm -rf /var/lib/apt/lists/*
WORKDIR /opt/pam
# The dependencies first, from pyproject.toml alone (an empty package and README stand in
# for src and the real README), so that a change of the source or the docs reinstalls only
# pam itself. The pip cache is a build cache mount: a rebuild after a dependency change
# downloads only what changed (where the index's answers may be cached).
COPY pyproject.toml ./
RUN --mount=type=cache,target=/root/.cache/pip \
    mkdir -p src/pam && touch src/pam/__init__.py README.md \
    && pip install ".[${EXTRAS}]" "setuptools>=69" && pip uninstall -y pam \
    && rm -rf src build README.md
# pam and the services build with the setuptools installed above (no isolated build env to
# download each time).
COPY README.md ./
COPY src ./src
RUN pip install --no-cache-dir --no-deps --no-build-isolation . && rm -rf build
# Every service package present in the tree (memory, robot_sim, camera, executor,
# predictor, reflector), each a thin package over pam, with what a service needs beyond
# pam (the memory service's PostgreSQL driver: a few MB, from the pip cache on a rebuild).
COPY services ./services
RUN --mount=type=cache,target=/root/.cache/pip pip install --no-build-isolation \
      $(for s in services/*/; do [ -f "$s/pyproject.toml" ] && echo "$s"; done) \
    && rm -rf services/*/build
RUN useradd --create-home --uid 10001 pam && mkdir -p /data /runs && chown pam /data /runs
USER pam
ENTRYPOINT ["pam"]
CMD ["serve", "--help"]

FROM base AS executor-lerobot
USER root
RUN --mount=type=cache,target=/root/.cache/pip pip install "lerobot[dataset,pi]==0.6.1"
USER pam
CMD ["serve", "executor", "--policy", "lerobot", "--addr", "0.0.0.0:50061"]
