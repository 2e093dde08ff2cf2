# dualrotor: one image for the API (`dualrotor serve`) and the workers (`dualrotor worker`).
#
#   docker build -t dualrotor .
#   docker run -p 8000:8000 -v dualrotor-data:/data dualrotor
#       -> API + dashboard + one worker, embedded SQLite store and broker in /data
#   docker compose up --scale worker=4
#       -> Redis + PostgreSQL + API + 4 worker containers (see docker-compose.yml)

FROM python:3.11-slim

# One BLAS/OpenMP thread per process: workers run N processes on N cores, and the small dense
# algebra of a run is faster (and rounds the same on every machine) on one thread.
# DUALROTOR_DATA_DIR holds the service data (the embedded SQLite store and broker when
# REDIS_URL / DATABASE_URL are unset, the worker log); NUMBA_CACHE_DIR the compiled kernels.
# Both live in the /data volume.
ENV PYTHONUNBUFFERED=1 \
    PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1 \
    OMP_NUM_THREADS=1 \
    OPENBLAS_NUM_THREADS=1 \
    MKL_NUM_THREADS=1 \
    DUALROTOR_DATA_DIR=/data \
    NUMBA_CACHE_DIR=/data/numba

RUN groupadd --system --gid 1000 dualrotor \
 && useradd --system --uid 1000 --gid dualrotor --create-home --home-dir /home/dualrotor \
        --shell /usr/sbin/nologin dualrotor

WORKDIR /src

# dependencies first, from pyproject.toml alone, so that a code change does not reinstall them
COPY pyproject.toml README.md ./
RUN python -c "import tomllib; p = tomllib.load(open('pyproject.toml', 'rb'))['project']; print(*p['dependencies'], *p['optional-dependencies']['postgres'], *p['optional-dependencies']['s3'], sep=chr(10))" > /tmp/requirements.txt \
 && pip install -r /tmp/requirements.txt \
 && rm /tmp/requirements.txt

# the package itself (non-editable); the source tree is removed afterwards so that
# `python -m celery` (which puts the working directory on sys.path) imports the installed copy
COPY . .
RUN pip install ".[postgres,s3]" \
 && cd / && rm -rf /src \
 && mkdir -p /data/numba && chown -R dualrotor:dualrotor /data

USER dualrotor
WORKDIR /home/dualrotor

# compile the numba kernels into /data/numba at build time: a new named volume is filled from
# the image, so the first job does not pay for compilation (numba recompiles by itself if the
# host CPU differs from the build machine's)
RUN dualrotor simulate --preset loose_rub --set simulation.duration=0.002 \
        --set simulation.discard=0 --quiet

VOLUME ["/data"]
EXPOSE 8000

HEALTHCHECK --interval=30s --timeout=10s --start-period=60s --retries=3 \
    CMD ["python", "-c", "import urllib.request; urllib.request.urlopen('http://127.0.0.1:8000/api/v1/health', timeout=5)"]

# default: the whole service in one container (API, dashboard, a worker; embedded store and
# broker unless REDIS_URL / DATABASE_URL are set).  docker-compose.yml overrides the command
# for its api (--no-worker) and worker services.
CMD ["dualrotor", "serve", "--host", "0.0.0.0", "--port", "8000"]
