# firedrop: one command to run, one to test.
#   make demo    service on 127.0.0.1:8000, viewer on 127.0.0.1:8080
#   make test    the whole suite (installs Debian chromium, proj-data and postgresql when root and missing)
#   make bench   speed and scale figures

VENV   ?= .venv
PYTHON ?= python3
PY     := $(VENV)/bin/python
RUNTIME_STAMP := $(VENV)/.firedrop-runtime
TEST_STAMP    := $(VENV)/.firedrop-test
# setuptools 84 warns on every editable install that a folder named like the package
# may shadow it; the clone's planner/, server/... are those folders by design, so it is silenced.
PIP_INSTALL   := PYTHONWARNINGS="ignore:Editable installation" $(PY) -m pip install --quiet -c constraints.txt

.PHONY: install install-runtime demo test bench browser geoid postgres lint clean constraints

$(PY):
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip

$(RUNTIME_STAMP): pyproject.toml constraints.txt | $(PY)
	$(PIP_INSTALL) -e '.[viewer]'
	touch $@

$(TEST_STAMP): pyproject.toml constraints.txt | $(PY)
	$(PIP_INSTALL) -e '.[test,viewer,postgres,ray]'
	touch $@ $(RUNTIME_STAMP)

install-runtime: $(RUNTIME_STAMP)

install: $(TEST_STAMP)

demo: $(RUNTIME_STAMP)
	$(VENV)/bin/firedrop demo

browser:
	@if [ -x /usr/bin/chromium ]; then :; \
	elif [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null; then \
		echo "installing Debian chromium for the viewer's browser tests"; \
		apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null; \
	else \
		echo "warning: /usr/bin/chromium is missing; install Debian's chromium (root) or the browser tests fail"; \
	fi

# The EGM96 grid behind AMSL heights (planner/terrain/geoid.py); without it exports keep relative heights.
geoid:
	@if [ -f /usr/share/proj/egm96_15.gtx ]; then :; \
	elif [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null; then \
		echo "installing Debian proj-data (the EGM96 geoid grid) for AMSL heights"; \
		apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq proj-data >/dev/null; \
	else \
		echo "warning: /usr/share/proj/egm96_15.gtx is missing; install Debian's proj-data (root) or the geoid tests fail"; \
	fi

# The PostgreSQL server binaries the store tests start a throwaway cluster with (tests/pg_cluster.py).
postgres:
	@if ls /usr/lib/postgresql/*/bin/initdb >/dev/null 2>&1; then :; \
	elif [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null; then \
		echo "installing Debian postgresql for the PostgreSQL store tests"; \
		apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq postgresql >/dev/null; \
	else \
		echo "warning: PostgreSQL's initdb is missing; install Debian's postgresql (root) or the PostgreSQL store tests fail"; \
	fi

test: install browser geoid postgres
	$(PY) -m pytest

bench: install
	$(VENV)/bin/firedrop compile-solvers   # once per machine (minutes); cached after
	$(PY) -m bench

lint: install
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .
	$(VENV)/bin/mypy

# The versions pinned in constraints.txt, from a fresh venv with every extra at the newest release.
constraints:
	rm -rf .venv-constraints && $(PYTHON) -m venv .venv-constraints
	.venv-constraints/bin/python -m pip install --quiet --upgrade pip
	.venv-constraints/bin/python -m pip install --quiet -e '.[test,viewer,postgres,ray]'
	{ sed -n '/^#/p' constraints.txt; .venv-constraints/bin/python -m pip freeze --exclude-editable; } > constraints.new
	mv constraints.new constraints.txt && rm -rf .venv-constraints

clean:
	rm -rf $(VENV) var .pytest_cache .hypothesis
