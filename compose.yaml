# firedrop beyond one box (docs/deployment.md): PostgreSQL, two planning-service
# replicas sharing it, a Ray head and a Ray worker that solve the plans, the viewer.
#   FIREDROP_API_KEY=change-me FIREDROP_DB_PASSWORD=change-me-too \
#   RAY_AUTH_TOKEN=$(openssl rand -hex 32) docker compose up --build
# then http://127.0.0.1:8000/docs (replica a), http://127.0.0.1:8001/docs (replica b)
# and the viewer on http://127.0.0.1:8080, on this machine.
# Every port is published on the host's loopback only: the viewer has no login of
# its own (viser has none), and whoever reaches it plans with its API key. To reach
# it from elsewhere, put an authenticating proxy in front, or tunnel:
#   ssh -L 8080:127.0.0.1:8080 <this host>
# More Ray workers: docker compose up --scale ray-worker=4.

# What both replicas share: the image, the database, the Ray cluster, the keys.
x-planner: &planner
  build:
    context: .
    target: service
  image: firedrop:latest
  environment:
    FIREDROP_API_KEYS: ${FIREDROP_API_KEY:?set FIREDROP_API_KEY (the key the viewer sends)}
    FIREDROP_DATABASE_URL: postgresql://firedrop:${FIREDROP_DB_PASSWORD:?set FIREDROP_DB_PASSWORD}@postgres:5432/firedrop
    FIREDROP_POOL: ray
    FIREDROP_RAY_ADDRESS: ray-head:6379
    # Ray's token authentication: the replicas join the cluster with the nodes' token.
    RAY_AUTH_TOKEN: &ray-token ${RAY_AUTH_TOKEN:?set RAY_AUTH_TOKEN (the Ray cluster's token, e.g. openssl rand -hex 32)}
    FIREDROP_JOB_LEASE_S: "30"
    # Ray actors (one CPU each) this replica keeps on the cluster; both replicas' sum
    # must fit the Ray nodes' CPUs.
    FIREDROP_WORKERS: "2"
  healthcheck:
    test: ["CMD", "python", "-c", "import urllib.request; urllib.request.urlopen('http://127.0.0.1:8000/healthz', timeout=4)"]
    interval: 30s
    timeout: 5s
    start_period: 60s
    retries: 3
  depends_on:
    postgres:
      condition: service_healthy
    ray-head:
      condition: service_healthy
  restart: unless-stopped

# The Ray nodes run the service image (the planner and its compiled solvers are in
# it); the replicas submit plans to them as Ray tasks.
x-ray: &ray
  image: firedrop:latest
  environment:
    FIREDROP_SOLVER_CACHE: /opt/firedrop/solvers
    # Every node and every client of the cluster holds the same token (Ray refuses others).
    RAY_AUTH_TOKEN: *ray-token
  # Ray keeps its object store in /dev/shm: Docker's 64 MB default is too small.
  shm_size: 1gb
  restart: unless-stopped

services:
  postgres:
    image: postgres:15.10-bookworm
    environment:
      POSTGRES_USER: firedrop
      POSTGRES_DB: firedrop
      POSTGRES_PASSWORD: ${FIREDROP_DB_PASSWORD:?set FIREDROP_DB_PASSWORD}
    volumes:
      - firedrop-db:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD", "pg_isready", "-U", "firedrop", "-d", "firedrop"]
      interval: 5s
      timeout: 5s
      start_period: 30s
      retries: 5
    restart: unless-stopped

  ray-head:
    <<: *ray
    command: ["ray", "start", "--head", "--port=6379", "--block"]
    healthcheck:
      test: ["CMD", "ray", "status", "--address=ray-head:6379"]
      interval: 10s
      timeout: 10s
      start_period: 30s
      retries: 5

  ray-worker:
    <<: *ray
    command: ["ray", "start", "--address=ray-head:6379", "--block"]
    # `ray start --block` exits when this node's Ray processes die (and restart brings
    # it back); the check is that the head is reachable from here.
    healthcheck:
      test: ["CMD", "ray", "status", "--address=ray-head:6379"]
      interval: 10s
      timeout: 10s
      start_period: 30s
      retries: 5
    depends_on:
      ray-head:
        condition: service_healthy

  planner-a:
    <<: *planner
    ports:
      - "127.0.0.1:8000:8000"

  planner-b:
    <<: *planner
    ports:
      - "127.0.0.1:8001:8000"

  viewer:
    build:
      context: .
      target: viewer
    image: firedrop-viewer:latest
    environment:
      FIREDROP_API_KEY: ${FIREDROP_API_KEY:?set FIREDROP_API_KEY (the key the viewer sends)}
    command: ["firedrop", "view", "--host", "0.0.0.0", "--port", "8080", "--allow-remote",
              "--server", "http://planner-a:8000"]
    ports:
      - "127.0.0.1:8080:8080"
    healthcheck:
      test: ["CMD", "python", "-c", "import urllib.request; urllib.request.urlopen('http://127.0.0.1:8080/', timeout=4)"]
      interval: 30s
      timeout: 5s
      start_period: 30s
      retries: 3
    depends_on:
      planner-a:
        condition: service_healthy
    restart: unless-stopped

volumes:
  firedrop-db:
