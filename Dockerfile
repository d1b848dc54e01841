# syntax=docker/dockerfile:1
# firedrop: the planning service (default target) and the operator viewer.
#   docker build -t firedrop .                          service: REST on 8000, no viewer
#   docker build -t firedrop-viewer --target viewer .   viewer: 8080, a client of the service
# Layers, slowest-changing first: the base, the dependencies (from pyproject.toml
# alone), the solvers compiled from planner/ (minutes; rebuilt only when the planner
# changes), then the source. A change under server/ or viewer/ rebuilds only the last.

# An exact tag: the same Python and Debian on every build. Pin the digest too when
# the registry is at hand: `docker buildx imagetools inspect python:3.11.11-slim-bookworm`
# gives it; write PYTHON_IMAGE=python:3.11.11-slim-bookworm@sha256:<digest>.
ARG PYTHON_IMAGE=python:3.11.11-slim-bookworm

FROM ${PYTHON_IMAGE} AS base
ENV PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1 \
    FIREDROP_DATA_DIR=/data \
    FIREDROP_SOLVER_CACHE=/opt/firedrop/solvers
RUN useradd --create-home --uid 10001 firedrop \
    && mkdir -p /data /opt/firedrop/solvers \
    && chown firedrop:firedrop /data
WORKDIR /app
# The EGM96 geoid grid behind AMSL heights (planner/terrain/geoid.py): Debian's proj-data,
# read by the PROJ that pyproj's wheel bundles; nothing is downloaded at run time.
RUN apt-get update \
    && apt-get install -y --no-install-recommends proj-data \
    && rm -rf /var/lib/apt/lists/*

# The runtime dependencies, read from pyproject.toml at the versions of
# constraints.txt (those CI tested): no source yet, so a code change reuses this
# layer. The import check fails the build if pymavlink (firedrop stream) did not
# install.
FROM base AS deps
COPY pyproject.toml constraints.txt ./
RUN python -c "import tomllib; print('\n'.join(tomllib.load(open('pyproject.toml', 'rb'))['project']['dependencies']))" > /tmp/requirements.txt \
    && pip install -c constraints.txt -r /tmp/requirements.txt \
    && python -c "from pymavlink.dialects.v20 import common"

# The solvers compiled to C (faster solves, instant worker start), from the planner
# alone: their cache key is a hash of the planner's modules, so the service finds
# them; --site: those of plans over a DEM too (the image has no compiler to add them
# later). The compiler stays in this stage.
FROM deps AS solvers
RUN apt-get update \
    && apt-get install -y --no-install-recommends gcc libc6-dev \
    && rm -rf /var/lib/apt/lists/*
COPY firedrop ./firedrop
COPY schemas ./schemas
COPY planner ./planner
RUN python -m firedrop compile-solvers --site

# The service: no viewer code, no viser, no compiler. With the extras that scale it
# out (docs/deployment.md): psycopg for FIREDROP_DATABASE_URL, Ray for FIREDROP_POOL=ray
# (the Ray nodes of compose.yaml run this image too).
FROM deps AS service
RUN python -c "import tomllib; extras = tomllib.load(open('pyproject.toml', 'rb'))['project']['optional-dependencies']; print('\n'.join(extras['postgres'] + extras['ray']))" > /tmp/scale.txt \
    && pip install -c constraints.txt -r /tmp/scale.txt \
    && python -c "import psycopg, psycopg_pool, ray"
COPY --from=solvers /opt/firedrop/solvers /opt/firedrop/solvers
# The image ships the libraries and no compiler: nothing to compile at start-up.
ENV FIREDROP_BACKGROUND_COMPILE=false
COPY pyproject.toml README.md ./
COPY firedrop ./firedrop
COPY schemas ./schemas
COPY planner ./planner
COPY flight ./flight
COPY sortie ./sortie
COPY server ./server
# The geoid check fails the build if PROJ does not use the EGM96 grid. The Monte Carlo's
# and the dense trajectory's numba kernels compiled into NUMBA_CACHE_DIR now (from /, so the installed package's
# files, the ones the service runs, key the cache), and the directory handed to the
# service's user: numba reads a cache only where it could write one. On a host whose CPU
# differs from the builder's numba compiles once more at the first plan, and keeps it.
ENV NUMBA_CACHE_DIR=/opt/firedrop/numba
RUN pip install --no-deps . && firedrop --version \
    && python -c "from planner.terrain import geoid; assert geoid.available(), 'no EGM96 grid'" \
    && cd / && python -c "from planner.risk import compiled; print('numba warm-up', compiled.warm_up())" \
    && python -c "from planner.report import dense_kernel; print('numba warm-up', dense_kernel.warm_up())" \
    && chown -R firedrop:firedrop /opt/firedrop/numba
USER firedrop
VOLUME ["/data"]
EXPOSE 8000
# Binding 0.0.0.0 needs API keys: pass FIREDROP_API_KEYS (comma-separated), or
# FIREDROP_ALLOW_UNAUTHENTICATED=true for a closed network.
HEALTHCHECK --interval=30s --timeout=5s --start-period=60s --retries=3 \
    CMD python -c "import urllib.request; urllib.request.urlopen('http://127.0.0.1:8000/healthz', timeout=4)"
CMD ["firedrop", "serve", "--host", "0.0.0.0", "--port", "8000"]

# The viewer: viser and the viewer's code, no solvers. viser has no login of its
# own, so `firedrop view` refuses a non-loopback bind without --allow-remote; a
# container must bind 0.0.0.0 to be reached at all, so publish the port on the
# host's loopback only (compose.yaml: 127.0.0.1:8080:8080) or put an
# authenticating proxy in front.
FROM deps AS viewer
RUN python -c "import tomllib; print('\n'.join(tomllib.load(open('pyproject.toml', 'rb'))['project']['optional-dependencies']['viewer']))" > /tmp/viewer.txt \
    && pip install -c constraints.txt -r /tmp/viewer.txt
COPY pyproject.toml README.md ./
COPY firedrop ./firedrop
COPY schemas ./schemas
COPY planner ./planner
COPY flight ./flight
COPY sortie ./sortie
COPY server ./server
COPY viewer ./viewer
RUN pip install --no-deps . && firedrop --version
USER firedrop
EXPOSE 8080
HEALTHCHECK --interval=30s --timeout=5s --start-period=30s --retries=3 \
    CMD python -c "import urllib.request; urllib.request.urlopen('http://127.0.0.1:8080/', timeout=4)"
CMD ["firedrop", "view", "--host", "0.0.0.0", "--port", "8080", "--allow-remote", \
     "--server", "http://planner:8000"]

# The default target (a plain `docker build .`) is the service.
FROM service
