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
FROM python:3.12-slim AS base
ENV PYTHONUNBUFFERED=1 PIP_NO_CACHE_DIR=1 PIP_DISABLE_PIP_VERSION_CHECK=1 \
    MUJOCO_GL=egl HF_HUB_OFFLINE=1
# EGL for headless MuJoCo renders (robot_sim); nothing else is needed at runtime.
RUN apt-get update \
    && apt-get install -y --no-install-recommends libegl1 libgles2 libgl1 libglib2.0-0 \
    && rm -rf /var/lib/apt/lists/*
WORKDIR /opt/pam
COPY pyproject.toml README.md ./
COPY src ./src
RUN pip install .
# Every service package present in the tree (memory, robot_sim, camera, executor,
# predictor, reflector); each is a thin package that depends only on pam.
COPY services ./services
RUN for s in services/*/; do \
      if [ -f "$s/pyproject.toml" ]; then pip install --no-deps "$s"; fi; \
    done
RUN useradd --create-home --uid 10001 pam && mkdir -p /data /runs && chown pam /data /runs
USER pam
ENTRYPOINT ["pam"]
CMD ["serve", "--help"]

FROM base AS executor-lerobot
USER root
RUN pip install "lerobot[pi]==0.6.1"
USER pam
CMD ["serve", "executor", "--policy", "lerobot", "--addr", "0.0.0.0:50061"]
