"""Dockerfile and compose.yaml, read as a reviewer would (there is no docker engine here).

The files are checked for what they promise (stage order, a pinned base, no
viewer in the service image, loopback-only ports), and the commands they run
are run here: the requirement lists they read out of pyproject.toml and the
``firedrop`` command lines they start.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import yaml

from firedrop.cli import _build_parser

REPO = Path(__file__).resolve().parents[1]
DOCKERFILE = (REPO / "Dockerfile").read_text()


def stages() -> dict[str, list[str]]:
    """Each ``FROM ... AS name`` stage's instructions (continuation lines joined)."""
    text = re.sub(r"\\\n\s*", " ", DOCKERFILE)
    found: dict[str, list[str]] = {}
    current = None
    for line in text.splitlines():
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        match = re.match(r"FROM (\S+)(?: AS (\w+))?", line)
        if match:
            current = match.group(2) or "default"
            found[current] = [line]
        elif current:
            found[current].append(line)
    return found


def test_the_base_is_an_exact_python_tag():
    base = re.search(r"ARG PYTHON_IMAGE=(\S+)", DOCKERFILE).group(1)
    assert re.fullmatch(r"python:3\.11\.\d+-slim-bookworm(@sha256:[0-9a-f]{64})?", base)


def test_dependencies_come_before_the_source_and_the_solvers_have_their_own_stage():
    found = stages()
    assert list(found)[:3] == ["base", "deps", "solvers"]
    deps = " ".join(found["deps"])
    assert "COPY pyproject.toml constraints.txt ./" in deps and "COPY firedrop" not in deps
    solvers = found["solvers"]
    # Every model, default nodes, the conventional drop, and the plans over a DEM.
    assert solvers[-1] == "RUN python -m firedrop compile-solvers --site"
    copied = {line.split()[1] for line in solvers if line.startswith("COPY")}
    assert copied == {"firedrop", "schemas", "planner"}  # not server/ or viewer/


def test_the_service_image_has_no_viewer_and_no_compiler():
    service = " ".join(stages()["service"])
    assert "viewer" not in service and "gcc" not in service
    assert "COPY --from=solvers /opt/firedrop/solvers" in service
    assert stages()["default"] == ["FROM service"]  # a plain `docker build .`


def _requirements(key: str) -> list[str]:
    """Run the Dockerfile's own one-liner that reads ``key`` of pyproject.toml."""
    line = next(ln for ln in DOCKERFILE.splitlines() if key in ln and "tomllib" in ln)
    # sh passes the double-quoted text as it is (a backslash-n stays two characters).
    code = re.search(r'python -c "(.*)" >', line).group(1)
    done = subprocess.run(
        [sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, check=True
    )
    return done.stdout.split("\n")


def test_the_runtime_requirements_leave_viser_to_the_viewer():
    runtime = _requirements("['project']['dependencies']")
    viewer = _requirements("['viewer']")
    assert any(r.startswith("fastapi-offline") for r in runtime)
    assert not any(r.startswith("viser") for r in runtime)
    assert [r for r in viewer if r] == ["viser>=1.0.10"]


def _normal(name: str) -> str:
    """A distribution's name as PyPI compares it (PEP 503)."""
    return re.sub(r"[-_.]+", "-", name).lower()


def _pinned() -> dict[str, str]:
    """constraints.txt as {normalised name: version}."""
    lines = (REPO / "constraints.txt").read_text().splitlines()
    pins = [ln.split("==") for ln in lines if ln and not ln.startswith("#")]
    return {_normal(name): version for name, version in pins}


def test_every_dependency_and_extra_is_pinned_where_make_and_the_image_install_it():
    import tomllib

    project = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]
    named = project["dependencies"] + sum(project["optional-dependencies"].values(), [])
    pins = _pinned()
    for requirement in named:
        name = re.split(r"[<>=!~\[; ]", requirement, maxsplit=1)[0]
        assert _normal(name) in pins, f"{name} not in constraints.txt"
    # Every pip install of a dependency list goes through the pins.
    makefile = (REPO / "Makefile").read_text().splitlines()
    (pip_install,) = [ln for ln in makefile if ln.startswith("PIP_INSTALL ")]
    assert "pip install" in pip_install and "-c constraints.txt" in pip_install
    installs = [ln for ln in makefile if "-e '." in ln and "venv-constraints" not in ln]
    assert len(installs) == 2 and all("$(PIP_INSTALL)" in ln for ln in installs), installs
    lines = DOCKERFILE.splitlines()
    docker = [ln for ln in lines if "pip install -" in ln and "--no-deps" not in ln]
    assert len(docker) == 3 and all("-c constraints.txt" in ln for ln in docker), docker


def _cmd(stage: str) -> list[str]:
    line = next(ln for ln in stages()[stage] if ln.startswith("CMD "))
    return json.loads(line[4:])


def _parsed(command: list[str]):
    """The options of a ``firedrop`` command line as the command takes them: ``firedrop view``
    hands its arguments to the viewer's own parser (exits 2 on an unknown option)."""
    assert command[0] == "firedrop"
    if command[1] == "view":
        from viewer.cli import build_parser

        return build_parser().parse_args(command[2:])
    return _build_parser().parse_args(command[1:])


def test_the_images_and_compose_run_commands_the_cli_takes():
    commands = [_cmd("service"), _cmd("viewer"), COMPOSE["viewer"]["command"]]
    for command in commands:
        _parsed(command)
    view = _parsed(_cmd("viewer"))
    assert view.host == "0.0.0.0" and view.allow_remote  # a container binds all to be reached


COMPOSE = yaml.safe_load((REPO / "compose.yaml").read_text())["services"]
REPLICAS = ("planner-a", "planner-b")
RAY_NODES = ("ray-head", "ray-worker")


def test_compose_publishes_every_port_on_loopback_only():
    assert set(COMPOSE) == {"postgres", "ray-head", "ray-worker", *REPLICAS, "viewer"}
    for name in REPLICAS:
        assert COMPOSE[name]["build"]["target"] == "service"
    assert COMPOSE["viewer"]["build"]["target"] == "viewer"
    for service in COMPOSE.values():
        for port in service.get("ports", []):
            assert port.startswith("127.0.0.1:"), port
    hosts = [p.rsplit(":", 2)[1] for s in COMPOSE.values() for p in s.get("ports", [])]
    assert len(hosts) == len(set(hosts)) == 3  # two replicas and the viewer, no clash
    assert "ports" not in COMPOSE["postgres"] and "ports" not in COMPOSE["ray-head"]


def test_every_compose_service_has_a_healthcheck_and_waits_for_what_it_needs():
    for name, service in COMPOSE.items():
        check = service.get("healthcheck", {})
        assert check.get("test", [None])[0] in ("CMD", "CMD-SHELL"), name
    for name in REPLICAS:
        needs = COMPOSE[name]["depends_on"]
        assert needs["postgres"]["condition"] == needs["ray-head"]["condition"] == "service_healthy"
    assert COMPOSE["ray-worker"]["depends_on"]["ray-head"]["condition"] == "service_healthy"
    # The viewer talks to a replica that is defined, once it is healthy.
    viewer = _parsed(COMPOSE["viewer"]["command"])
    target = viewer.server.split("//")[1].split(":")[0]
    assert COMPOSE["viewer"]["depends_on"][target]["condition"] == "service_healthy"


def test_the_replicas_share_one_database_and_one_ray_cluster():
    from server.core.config import Settings

    environments = [COMPOSE[name]["environment"] for name in REPLICAS]
    assert environments[0] == environments[1]
    env = environments[0]
    for name in env:  # every variable is a setting the service reads (no typo goes unread)
        if name != "RAY_AUTH_TOKEN":  # Ray's own, read by ray.init
            assert name.removeprefix("FIREDROP_").lower() in Settings.model_fields, name
    url = env["FIREDROP_DATABASE_URL"]
    assert url.startswith("postgresql://firedrop:") and url.endswith("@postgres:5432/firedrop")
    # The password is the one variable both sides read, never written into the file.
    password = COMPOSE["postgres"]["environment"]["POSTGRES_PASSWORD"]
    assert password.startswith("${FIREDROP_DB_PASSWORD") and "${FIREDROP_DB_PASSWORD" in url
    assert env["FIREDROP_POOL"] == "ray" and env["FIREDROP_RAY_ADDRESS"] == "ray-head:6379"
    assert "FIREDROP_API_KEYS" in env
    assert COMPOSE["postgres"]["image"].startswith("postgres:15")


def test_every_ray_node_and_replica_holds_the_one_cluster_token():
    # Ray's token authentication: a node or client with another token (or none) is refused.
    tokens = {COMPOSE[name]["environment"]["RAY_AUTH_TOKEN"] for name in (*REPLICAS, *RAY_NODES)}
    assert len(tokens) == 1, tokens
    (token,) = tokens
    # Asked of whoever runs compose, never written into the file.
    assert token.startswith("${RAY_AUTH_TOKEN:?"), token


def test_the_ray_nodes_run_the_firedrop_image():
    image = COMPOSE["planner-a"]["image"]
    assert COMPOSE["ray-head"]["image"] == COMPOSE["ray-worker"]["image"] == image
    assert COMPOSE["ray-head"]["command"] == ["ray", "start", "--head", "--port=6379", "--block"]
    assert COMPOSE["ray-worker"]["command"] == [
        "ray",
        "start",
        "--address=ray-head:6379",
        "--block",
    ]


def test_the_service_image_installs_the_scale_out_extras():
    service = stages()["service"]
    line = next(ln for ln in service if "optional-dependencies" in ln)
    code = re.search(r'python -c "(.*?)" >', line).group(1)
    done = subprocess.run(
        [sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, check=True
    )
    names = {re.split(r"[\[<>=]", r)[0] for r in done.stdout.split("\n") if r}
    assert names == {"psycopg", "psycopg-pool", "ray"}
