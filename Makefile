# Olga: `make demo` sets everything up and runs the main job; `make test` sets up and runs the tests.
#
# Python packages come from requirements.lock (exact versions with hashes, every extra, for every
# supported Python; docs/install.md).  After changing a dependency in pyproject.toml: `make lock`
# and commit both files.  `make upgrade` moves the lock to the newest releases and runs the tests;
# `make test-latest` runs the suite in a separate venv on the newest releases without the lock.
VENV    ?= .venv
PY      := $(VENV)/bin/python
LOCK    := requirements.lock
STAMP   := $(VENV)/.installed
UV      := $(VENV)/bin/uv
GLTFVAL := .tools/gltf/node_modules/gltf-validator/package.json
XVFB    := xvfb-run -a -s "-screen 0 1280x1024x24"
PYTEST  ?= -q
export EGL_PLATFORM ?= surfaceless
# the Pythons and options the lock is made for (keep in step with requires-python)
LOCKOPTS := pyproject.toml --all-extras --universal --generate-hashes --python-version 3.10 \
            --quiet --custom-compile-command "make lock"
LATEST  := .venv-latest

.PHONY: system setup demo test lint typecheck bench lock upgrade test-latest wheel doctor clean

# The venv is (re)installed when the lock, pyproject.toml or the build step changed; else nothing
# is done.  Exact pins with hashes first, then Olga itself (editable, no dependencies of its own).
$(STAMP): $(LOCK) pyproject.toml setup.py
	@test -x $(PY) || python3 -m venv $(VENV)
	@$(PY) tools/lockcheck.py $(LOCK) pyproject.toml
	$(PY) -m pip install -q --require-hashes -r $(LOCK)
	$(PY) -m pip install -q --no-deps --no-build-isolation -e .
	@touch $@

$(GLTFVAL):
	mkdir -p .tools/gltf
	cd .tools/gltf && npm install --silent --no-audit --no-fund --prefix . gltf-validator@2.0.0-dev.3.10

system:
	@bash tools/setup-system.sh

setup: system $(STAMP) $(GLTFVAL)

demo: setup
	$(PY) -m olga.demo

lint: setup
	$(VENV)/bin/ruff check olga editor tests characters tools
	$(VENV)/bin/mypy

# pytest's exit 5 (no test collected) fails too, with its own message: a suite that runs nothing
# is broken, never green.
test: lint
	@$(XVFB) $(VENV)/bin/pytest $(PYTEST); rc=$$?; \
	  if [ $$rc -eq 5 ]; then echo "make test: pytest collected no tests (exit 5): failing" >&2; fi; \
	  exit $$rc

doctor: setup
	$(VENV)/bin/olga doctor

# Regenerate the lock after a dependency change in pyproject.toml; pins already in the lock are
# kept where they still fit.
lock: system
	@test -x $(UV) || { test -x $(PY) || python3 -m venv $(VENV); $(PY) -m pip install -q uv; }
	$(UV) pip compile $(LOCKOPTS) -o $(LOCK)
	@$(PY) tools/lockcheck.py $(LOCK) pyproject.toml
	@git diff --stat -- $(LOCK) || true

# Every pin to its newest release, show what moved, install, run the tests.
upgrade: system
	@test -x $(UV) || { test -x $(PY) || python3 -m venv $(VENV); $(PY) -m pip install -q uv; }
	@cp $(LOCK) $(LOCK).before
	$(UV) pip compile $(LOCKOPTS) --upgrade -o $(LOCK)
	@echo "== what moved for this Python (old -> new):"
	@$(PY) tools/lockcheck.py --diff $(LOCK).before $(LOCK)
	@rm -f $(LOCK).before
	@git diff --stat -- $(LOCK) || true
	@$(MAKE) test || { echo "make upgrade: the tests fail with the new versions (see above);" \
	    "commit nothing, or go back with: git checkout $(LOCK) && make setup" >&2; exit 1; }
	@echo "make upgrade: the tests pass; commit $(LOCK)"

# The newest release of every dependency and extra, in a separate venv, without the lock: drift
# is seen here before users see it.
test-latest: system $(GLTFVAL)
	@test -x $(UV) || $(MAKE) setup
	rm -rf $(LATEST)
	python3 -m venv $(LATEST)
	$(UV) pip compile pyproject.toml --all-extras --upgrade --quiet --python $(LATEST)/bin/python \
	    -o $(LATEST)/latest.txt
	$(LATEST)/bin/python -m pip install -q -r $(LATEST)/latest.txt
	$(LATEST)/bin/python -m pip install -q --no-deps --no-build-isolation -e .
	@$(PY) tools/lockcheck.py --diff $(LOCK) $(LATEST)/latest.txt
	$(XVFB) $(LATEST)/bin/pytest $(PYTEST) -p no:cacheprovider

# sdist and wheel in dist/ (the wheel holds the Tcl package, the characters and the tables).
wheel: setup
	rm -rf dist build
	$(PY) -m build --no-isolation

typecheck: setup
	$(VENV)/bin/mypy

bench: setup
	$(VENV)/bin/olga bench deform
	$(VENV)/bin/olga bench render
	$(VENV)/bin/olga bench speech
	$(VENV)/bin/olga bench export

clean:
	rm -rf $(VENV) $(LATEST) .tools build dist *.egg-info
