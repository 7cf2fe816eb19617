# posetransfer with compose (docker compose or podman-compose), from the repository root:
#   docker compose -f deploy/compose.yaml up -d server            # serve the shipped models
#   docker compose -f deploy/compose.yaml --profile train run --rm trainer
# The trainer publishes a new model version into the shared `models` volume; the server
# loads it while it serves (hot reload) and keeps serving the old one until it is ready.
name: posetransfer
services:
  server:
    build:
      context: ..
      dockerfile: Dockerfile
    image: localhost/posetransfer:latest
    command: ["--address=0.0.0.0:50051", "--allow_insecure", "--metrics_address=0.0.0.0:9090",
              "--model_root=/models", "--default_model=humanoid", "--drain_seconds=25"]
    ports:
      - "127.0.0.1:50051:50051"   # gRPC
      - "127.0.0.1:9090:9090"     # Prometheus /metrics
    volumes:
      - models:/models
    healthcheck:
      test: ["CMD", "posetransfer", "health", "--deadline", "3"]
      interval: 10s
      timeout: 5s
      start_period: 120s
      retries: 3
    stop_signal: SIGTERM
    stop_grace_period: 40s        # more than --drain_seconds
    restart: unless-stopped
  trainer:
    image: localhost/posetransfer:latest
    profiles: ["train"]
    entrypoint: ["/bin/sh", "-c"]
    command:
      - >-
        posetransfer-synth --out /work/data --preset small &&
        posetransfer-train --data /work/data --species humanoid --preset quick
        --model_root /models --name humanoid --work_dir /work/train
    volumes:
      - models:/models
      - trainer-work:/work
    depends_on:
      server:
        condition: service_healthy
volumes:
  models: {}
  trainer-work: {}
