# dualrotor as a service: Redis (broker) + PostgreSQL (store) + API + scalable workers.
#
#   docker compose up -d                       # one worker container
#   docker compose up -d --scale worker=8      # eight worker containers
#   open http://localhost:8000/                # dashboard; API docs at /docs
#
# Settings come from the environment or an .env file next to this one (all optional):
#   DUALROTOR_CONCURRENCY          worker processes per worker container (default 2)
#   DUALROTOR_TASK_TIME_LIMIT      hard limit of one task [s] (default 3600)
#   DUALROTOR_TASK_SOFT_TIME_LIMIT soft limit [s] (default 3300, must be below the hard one)
#   DUALROTOR_VISIBILITY_TIMEOUT   Redis redelivers an unacknowledged task after this [s]
#                                  (default 7200, must exceed DUALROTOR_TASK_TIME_LIMIT)
#   DUALROTOR_API_TOKENS           comma-separated bearer tokens; empty = no authentication.
#                                  Set tokens before exposing port 8000 beyond this machine.
#   DUALROTOR_CORS_ORIGINS         comma-separated origins allowed by CORS; empty = CORS off
#   POSTGRES_PASSWORD              database password (default dualrotor; URL-safe characters only,
#                                  it is also part of DATABASE_URL below)
#   MINIO_ROOT_USER / MINIO_ROOT_PASSWORD
#                                  credentials of the MinIO artifact store (defaults dualrotor /
#                                  dualrotor-secret; the password needs at least 8 characters)
#
# Result arrays go to MinIO (an S3-compatible store; any other, AWS S3 included, works the same
# with DUALROTOR_ARTIFACTS_URL, DUALROTOR_S3_ENDPOINT_URL and AWS_* set); PostgreSQL keeps the
# metadata and fingerprints.  `docker compose exec api dualrotor store stats` shows what uses
# the space.

name: dualrotor

x-dualrotor-environment: &dualrotor-environment
  REDIS_URL: redis://redis:6379/0
  DATABASE_URL: postgresql+psycopg://dualrotor:${POSTGRES_PASSWORD:-dualrotor}@postgres:5432/dualrotor
  DUALROTOR_DATA_DIR: /data
  NUMBA_CACHE_DIR: /data/numba
  # os.cpu_count() in a container is the host's core count, so set the process count explicitly
  DUALROTOR_CONCURRENCY: ${DUALROTOR_CONCURRENCY:-2}
  DUALROTOR_TASK_TIME_LIMIT: ${DUALROTOR_TASK_TIME_LIMIT:-3600}
  DUALROTOR_TASK_SOFT_TIME_LIMIT: ${DUALROTOR_TASK_SOFT_TIME_LIMIT:-3300}
  DUALROTOR_VISIBILITY_TIMEOUT: ${DUALROTOR_VISIBILITY_TIMEOUT:-7200}
  DUALROTOR_API_TOKENS: ${DUALROTOR_API_TOKENS:-}
  DUALROTOR_CORS_ORIGINS: ${DUALROTOR_CORS_ORIGINS:-}
  DUALROTOR_ARTIFACTS_URL: s3://dualrotor/arrays
  DUALROTOR_S3_ENDPOINT_URL: http://minio:9000
  AWS_ACCESS_KEY_ID: ${MINIO_ROOT_USER:-dualrotor}
  AWS_SECRET_ACCESS_KEY: ${MINIO_ROOT_PASSWORD:-dualrotor-secret}
  AWS_DEFAULT_REGION: us-east-1

# shared by api and worker: one image, built from this directory
x-dualrotor-service: &dualrotor-service
  image: dualrotor:latest
  build: .
  environment: *dualrotor-environment
  volumes:
    # numba kernel cache (filled from the image on first use) and service data
    - dualrotor-data:/data
  depends_on:
    redis:
      condition: service_healthy
    postgres:
      condition: service_healthy
    minio-bucket:
      condition: service_completed_successfully
  init: true
  restart: unless-stopped

services:
  redis:
    image: redis:7
    command: ["redis-server", "--appendonly", "yes"]
    volumes:
      - redis-data:/data
    healthcheck:
      test: ["CMD", "redis-cli", "ping"]
      interval: 10s
      timeout: 5s
      retries: 5
      start_period: 10s
    restart: unless-stopped

  postgres:
    image: postgres:16
    environment:
      POSTGRES_USER: dualrotor
      POSTGRES_PASSWORD: ${POSTGRES_PASSWORD:-dualrotor}
      POSTGRES_DB: dualrotor
    volumes:
      - postgres-data:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD-SHELL", "pg_isready -U dualrotor -d dualrotor"]
      interval: 10s
      timeout: 5s
      retries: 5
      start_period: 20s
    restart: unless-stopped

  minio:
    image: minio/minio:latest
    command: ["server", "/data", "--console-address", ":9001"]
    environment:
      MINIO_ROOT_USER: ${MINIO_ROOT_USER:-dualrotor}
      MINIO_ROOT_PASSWORD: ${MINIO_ROOT_PASSWORD:-dualrotor-secret}
    volumes:
      - minio-data:/data
    healthcheck:
      test: ["CMD", "mc", "ready", "local"]
      interval: 10s
      timeout: 5s
      retries: 5
      start_period: 10s
    restart: unless-stopped

  # creates the bucket once (an existing bucket is kept), then exits
  minio-bucket:
    image: minio/mc:latest
    depends_on:
      minio:
        condition: service_healthy
    environment:
      MC_HOST_store: http://${MINIO_ROOT_USER:-dualrotor}:${MINIO_ROOT_PASSWORD:-dualrotor-secret}@minio:9000
    command: ["mb", "--ignore-existing", "store/dualrotor"]
    restart: "no"

  api:
    <<: *dualrotor-service
    command: ["dualrotor", "serve", "--host", "0.0.0.0", "--port", "8000", "--no-worker"]
    ports:
      - "8000:8000"
    healthcheck:
      test: ["CMD", "python", "-c",
             "import urllib.request; urllib.request.urlopen('http://127.0.0.1:8000/api/v1/health', timeout=5)"]
      interval: 30s
      timeout: 10s
      retries: 3
      start_period: 30s

  worker:
    <<: *dualrotor-service
    # execs `celery -A worker.celery_app worker -Q interactive,batch -c $DUALROTOR_CONCURRENCY`;
    # no container_name and no ports, so `--scale worker=N` works.  Node name: celery@<hostname>.
    command: ["dualrotor", "worker"]
    healthcheck:
      test: ["CMD-SHELL", "celery -A worker.celery_app inspect ping -d celery@$$HOSTNAME --timeout 10 > /dev/null"]
      interval: 60s
      timeout: 30s
      retries: 3
      # the worker loads (or compiles) the numba kernels before it answers
      start_period: 120s
    # SIGTERM = warm shutdown.  A task still running when the grace period ends is killed;
    # it was acknowledged late, so it is delivered again (and its job re-queued by the API's
    # stale-job recovery).
    stop_grace_period: 30s

volumes:
  redis-data:
  postgres-data:
  minio-data:
  dualrotor-data:
