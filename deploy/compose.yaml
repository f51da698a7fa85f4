# The PAM stack, one service per container, talking over a Zenoh router (pub/sub) and gRPC
# (memory, executor). Published on the host: the router's mutual-TLS listener, the memory
# service on 127.0.0.1 only, and vLLM (profile gpu). Run from this folder:
#   docker compose build && docker compose up            # CPU-only: embedded backends
#   docker compose --profile gpu up                      # + vLLM serving Qwen on a GPU
# tests/services/test_compose.py checks this file against the CLI and starts memory,
# robot-sim and camera from it as local processes, so it cannot rot; `make compose-smoke`
# (deploy/compose_smoke.py) runs it for real in containers and through a simulated day.
#
# Health: every service has a health check (python -m pam.healthcheck: gRPC health for
# memory and executor, the router's answer, each Zenoh service's liveliness token), and a
# service starts only once what it depends on is healthy. A crashed container is restarted
# (restart: unless-stopped); a SIGTERM stop (docker compose stop/down) exits 0 and stays down.
name: pam

x-pam-service: &pam-service
  image: ${PAM_IMAGE:-pam:latest}
  build:
    context: ..
    dockerfile: deploy/Dockerfile
    target: base # executor-lerobot: the LeRobot executor's image
    args:
      BASE: ${PAM_BASE_IMAGE:-python:3.12-slim}
  restart: unless-stopped
  stop_signal: SIGTERM # every service stops cleanly on SIGTERM
  stop_grace_period: 15s
  depends_on:
    zenoh: { condition: service_healthy }

# The checks of the Zenoh services: is the service's liveliness token on the router?
x-health: &health
  interval: 5s
  timeout: 10s
  retries: 6
  start_period: 120s # the predictor and reflector load the embedding model first

services:
  # The router: zenohd's Zenoh, through the Python binding (python -m pam.bus.router), so
  # the stack needs no second image; the same router.json5 also runs in eclipse/zenoh.
  zenoh:
    image: ${PAM_IMAGE:-pam:latest}
    entrypoint: ["python", "-m", "pam.bus.router"]
    command: ["--config", "/etc/zenoh/router.json5"]
    restart: unless-stopped
    stop_signal: SIGTERM
    healthcheck:
      test: ["CMD", "python", "-m", "pam.healthcheck", "router", "tcp/127.0.0.1:7447"]
      interval: 5s
      timeout: 10s
      retries: 6
      start_period: 30s
    volumes:
      - ./zenoh/router.json5:/etc/zenoh/router.json5:ro
      # make_certs.sh writes ./zenoh/certs; without its files the TLS listener cannot open
      # and the router exits with that reason in its log.
      - ${PAM_ZENOH_CERTS:-./zenoh/certs}:/etc/zenoh/certs:ro
    ports:
      # Only the mutual-TLS listener leaves the host; tcp/7447 stays on the compose network.
      - "${PAM_ZENOH_TLS_PORT:-7448}:7448"

  memory:
    <<: *pam-service
    depends_on: {}
    # PAM_MEMORY_DB: the SQLite file on the memory-db volume (default), or with the
    # 'postgres' profile postgresql://pam:${PAM_PG_PASSWORD}@postgres:5432/pam. Until the
    # database answers the service exits 1 at start and is restarted.
    command: ["serve", "memory", "--db", "${PAM_MEMORY_DB:-/data/memory.db}", "--addr", "0.0.0.0:50051"]
    healthcheck:
      test: ["CMD", "python", "-m", "pam.healthcheck", "grpc", "127.0.0.1:50051"]
      interval: 5s
      timeout: 10s
      retries: 6
      start_period: 30s
    environment:
      PAM_MEMORY_TOKEN: ${PAM_MEMORY_TOKEN:-}
    volumes:
      - memory-db:/data
    ports:
      # On the host's loopback only: without PAM_MEMORY_TOKEN anyone who reaches this port
      # can change or delete memories, and reads (a person's routine) stay open even with
      # it. To serve other machines, set PAM_MEMORY_TOKEN, add --tls-cert/--tls-key to the
      # command (mounting the files), and only then put a reachable address for 127.0.0.1.
      - "127.0.0.1:${PAM_MEMORY_PORT:-50051}:50051"

  robot-sim:
    <<: *pam-service
    # The simulated world starts its day once the rest of the stack is listening, so that
    # the camera records and System 2 sees the day from its first second.
    depends_on:
      zenoh: { condition: service_healthy }
      camera: { condition: service_healthy }
      executor: { condition: service_healthy }
      predictor: { condition: service_healthy }
      reflector: { condition: service_healthy }
    healthcheck:
      <<: *health
      test: ["CMD", "python", "-m", "pam.healthcheck", "token", "tcp/zenoh:7447",
             "pam/${PAM_ROBOT:-desk}/health/robot_sim"]
    command:
      - serve
      - robot_sim
      - --routine
      - ${PAM_ROUTINE:-scenario_a}
      - --day
      - "1"
      - --days
      - ${PAM_DAYS:-5}
      - --rate
      - ${PAM_SIM_RATE:-10}
      - --render
      - ${PAM_RENDER:-320x240}
      - --render-fps
      - "2"
      - --out
      - /runs/truth
      - --hold
      - --robot
      - ${PAM_ROBOT:-desk}
      - --zenoh-config
      - /etc/pam/zenoh-client.json5
      - --zenoh-mode
      - client
      - --zenoh-connect
      - tcp/zenoh:7447
    environment:
      MUJOCO_GL: egl
    volumes:
      - runs:/runs
      - ./zenoh/client.json5:/etc/pam/zenoh-client.json5:ro

  camera:
    <<: *pam-service
    healthcheck:
      <<: *health
      test: ["CMD", "python", "-m", "pam.healthcheck", "token", "tcp/zenoh:7447",
             "pam/${PAM_ROBOT:-desk}/health/camera"]
    command:
      - serve
      - camera
      - --source
      - zenoh
      - --record-dir
      - /runs/recorded
      - --retention-days
      - "14"
      - --catalog
      - ${PAM_ROUTINE:-scenario_a}
      - --robot
      - ${PAM_ROBOT:-desk}
      - --zenoh-config
      - /etc/pam/zenoh-client.json5
      - --zenoh-mode
      - client
      - --zenoh-connect
      - tcp/zenoh:7447
    volumes:
      - runs:/runs
      - ./zenoh/client.json5:/etc/pam/zenoh-client.json5:ro

  predictor:
    <<: *pam-service
    depends_on:
      zenoh: { condition: service_healthy }
      memory: { condition: service_healthy }
      executor: { condition: service_healthy }
    healthcheck:
      <<: *health
      test: ["CMD", "python", "-m", "pam.healthcheck", "token", "tcp/zenoh:7447",
             "pam/${PAM_ROBOT:-desk}/health/predictor"]
    command:
      - serve
      - predictor
      - --routine
      - ${PAM_ROUTINE:-scenario_a}
      - --memory-addr
      - memory:50051
      - --memory-user
      - ${PAM_USER:-alice}
      - --executor-addr
      - executor:50061
      - --backend
      - ${PAM_BACKEND:-embedded}
      - --vlm-url
      - http://vllm:8000/v1
      - --vlm-model
      - ${PAM_VLM_MODEL:-Qwen/Qwen3.5-27B-FP8}
      - --robot
      - ${PAM_ROBOT:-desk}
      - --zenoh-config
      - /etc/pam/zenoh-client.json5
      - --zenoh-mode
      - client
      - --zenoh-connect
      - tcp/zenoh:7447
    volumes:
      - ./zenoh/client.json5:/etc/pam/zenoh-client.json5:ro

  reflector:
    <<: *pam-service
    depends_on:
      zenoh: { condition: service_healthy }
      memory: { condition: service_healthy }
    healthcheck:
      <<: *health
      test: ["CMD", "python", "-m", "pam.healthcheck", "token", "tcp/zenoh:7447",
             "pam/${PAM_ROBOT:-desk}/health/reflector"]
    command:
      - serve
      - reflector
      - --routine
      - ${PAM_ROUTINE:-scenario_a}
      - --memory-addr
      - memory:50051
      - --memory-user
      - ${PAM_USER:-alice}
      - --backend
      - ${PAM_BACKEND:-embedded}
      - --vlm-url
      - http://vllm:8000/v1
      - --vlm-model
      - ${PAM_VLM_MODEL:-Qwen/Qwen3.5-27B-FP8}
      - --robot
      - ${PAM_ROBOT:-desk}
      - --zenoh-config
      - /etc/pam/zenoh-client.json5
      - --zenoh-mode
      - client
      - --zenoh-connect
      - tcp/zenoh:7447
    environment:
      PAM_MEMORY_TOKEN: ${PAM_MEMORY_TOKEN:-}
    volumes:
      - runs:/runs:ro
      - ./zenoh/client.json5:/etc/pam/zenoh-client.json5:ro

  executor:
    <<: *pam-service
    healthcheck:
      <<: *health
      test: ["CMD", "python", "-m", "pam.healthcheck", "grpc", "127.0.0.1:50061"]
    # Its gRPC port is not published: the executor has neither token nor TLS, and whoever
    # reaches it can dispatch tasks to the robot. The predictor calls it on this network.
    command:
      - serve
      - executor
      - --addr
      - 0.0.0.0:50061
      - --scenario
      - ${PAM_ROUTINE:-scenario_a}
      - --world
      - robot_sim
      - --robot
      - ${PAM_ROBOT:-desk}
      - --zenoh-config
      - /etc/pam/zenoh-client.json5
      - --zenoh-mode
      - client
      - --zenoh-connect
      - tcp/zenoh:7447
    volumes:
      - ./zenoh/client.json5:/etc/pam/zenoh-client.json5:ro

  # PostgreSQL for the memory service (profile 'postgres'), so that memory replicas and
  # machines share one store (services/memory/README.md):
  #   PAM_PG_PASSWORD=... PAM_MEMORY_DB=postgresql://pam:...@postgres:5432/pam \
  #       docker compose --profile postgres up
  # Not published on the host: only the compose network reaches it. Offline (no image
  # registry), PAM_PG_IMAGE=localhost/pam-postgres, built from Debian's packages by
  # deploy/postgres/Dockerfile, reads the same variables.
  postgres:
    image: ${PAM_PG_IMAGE:-docker.io/library/postgres:16-bookworm}
    profiles: [postgres]
    restart: unless-stopped
    stop_grace_period: 30s
    environment:
      POSTGRES_USER: pam
      POSTGRES_DB: pam
      POSTGRES_PASSWORD: ${PAM_PG_PASSWORD:-}
    healthcheck:
      test: ["CMD", "pg_isready", "-U", "pam", "-d", "pam"]
      interval: 5s
      timeout: 5s
      retries: 12
      start_period: 20s
    volumes:
      - pg-data:/var/lib/postgresql/data

  # The VLM for System 2 on a GPU machine (profile 'gpu'); on a separate machine run only
  # this block there and point --vlm-url at it (deploy/README.md).
  vllm:
    image: vllm/vllm-openai:v0.17.0
    profiles: [gpu]
    restart: unless-stopped
    command:
      - --model
      - ${PAM_VLM_MODEL:-Qwen/Qwen3.5-27B-FP8}
      - --reasoning-parser
      - qwen3
      - --max-model-len
      - "65536"
      - --limit-mm-per-prompt
      - '{"image": 200, "video": 0}'
      - --port
      - "8000"
    environment:
      HF_TOKEN: ${HF_TOKEN:-}
    volumes:
      - hf-cache:/root/.cache/huggingface
    ipc: host
    ports:
      # On every interface, for a predictor on another machine: vLLM answers anyone who
      # reaches it unless started with --api-key (then give the predictor --vlm-api-key).
      - "${PAM_VLM_PORT:-8000}:8000"
    deploy:
      resources:
        reservations:
          devices:
            - driver: nvidia
              count: 1
              capabilities: [gpu]

volumes:
  memory-db: {} # the SQLite file of every memory version: back this volume up
  pg-data: {} # with the 'postgres' profile: the database of every memory version
  runs: {} # day folders: the simulator's ground truth and the camera's recordings
  hf-cache: {} # model weights for vLLM
