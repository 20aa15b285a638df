# pelican-pin: `make verify` and `make test` are all a fresh clone needs (Python 3.11, pip, make).
PYTHON ?= $(shell command -v python3.11 2>/dev/null || command -v python3)
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: verify test lint format bench mutation urdf picture browser clean help

help:
	@echo "make verify    set up .venv, then run 'pelican-pin verify' (the main job)"
	@echo "make test      set up .venv, then run the whole test suite"
	@echo "make lint      ruff check, format check and mypy"
	@echo "make bench     run the benchmarks and write benchmarks/README.md from their output"
	@echo "make mutation  mutation testing of the analytic model and the URDF"
	@echo "make urdf      regenerate urdf/pelican.urdf from pelican_pin.PELICAN"
	@echo "make picture   redraw docs/pelican.png with the package and headless Chromium"

$(STAMP): pyproject.toml constraints.txt
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet -c constraints.txt --upgrade pip
	$(BIN)/python -m pip install --quiet -c constraints.txt --build-constraint constraints.txt \
	  -e ".[dev]"
	@touch $(STAMP)

verify: $(STAMP)
	$(BIN)/pelican-pin verify

test: $(STAMP) browser
	$(BIN)/python -m pytest -q --numprocesses=auto --dist=loadfile

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/mypy

format: $(STAMP)
	$(BIN)/ruff format .
	$(BIN)/ruff check --fix .

bench: $(STAMP)
	$(BIN)/python benchmarks/report.py

mutation: $(STAMP)
	bash -o pipefail -c '$(BIN)/python tools/mutation.py | tee benchmarks/mutation.txt'

urdf: $(STAMP)
	$(BIN)/pelican-pin urdf --out urdf/pelican.urdf

picture: $(STAMP) browser
	$(BIN)/python tools/render_picture.py

# Headless Chromium for the browser test (Debian's package). Installed when missing and we
# can (root with apt-get); otherwise the browser test skips and says why.
browser:
	@command -v chromium >/dev/null 2>&1 || { \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
	    echo "installing chromium for the browser test"; \
	    (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null) \
	      || echo "could not install chromium: the browser test will be skipped"; \
	  else echo "chromium not found and cannot be installed here: the browser test will be skipped"; fi; }

clean:
	rm -rf $(VENV) build dist .pytest_cache .ruff_cache .hypothesis
