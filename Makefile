# Olga: `make demo` sets everything up and runs the main job; `make test` sets up and runs the tests.
VENV    ?= .venv
PY      := $(VENV)/bin/python
STAMP   := $(VENV)/.installed
GLTFVAL := .tools/gltf/node_modules/gltf-validator/package.json
XVFB    := xvfb-run -a -s "-screen 0 1280x1024x24"
export EGL_PLATFORM ?= surfaceless

.PHONY: system setup demo test lint typecheck bench clean

$(STAMP): pyproject.toml
	python3 -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[dev]'
	touch $@

$(GLTFVAL):
	mkdir -p .tools/gltf
	cd .tools/gltf && npm install --silent --no-audit --no-fund --prefix . gltf-validator@2.0.0-dev.3.10

system:
	@bash tools/setup-system.sh

setup: system $(STAMP) $(GLTFVAL)

demo: setup
	$(PY) -m olga.demo

test: setup
	$(VENV)/bin/ruff check olga editor tests characters tools
	$(VENV)/bin/mypy
	$(XVFB) $(VENV)/bin/pytest -q

typecheck: setup
	$(VENV)/bin/mypy

bench: setup
	$(VENV)/bin/olga bench deform
	$(VENV)/bin/olga bench render
	$(VENV)/bin/olga bench speech

clean:
	rm -rf $(VENV) .tools build *.egg-info
