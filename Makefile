# linkc developer tasks. `make demo` and `make test` work on a fresh machine.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: install validators test lint demo schemas bench fuzz pictures clean

# byte-compiled modules written explicitly: with PYTHONDONTWRITEBYTECODE set (as on the CI
# machines) every start would otherwise compile linkc's modules from source (about 0.1 s)
install: $(STAMP)
	@$(BIN)/python -m compileall -q linkc

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip
	$(BIN)/pip install -q -e '.[dev]'
	touch $(STAMP)

lint: install
	$(BIN)/ruff check linkc tests bench tools

# the real VRML/glTF/Graphviz validators used by the export tests (they skip without them)
validators:
	@bash tools/install-validators.sh || echo "warning: validators not installed; their tests will skip" >&2

# the suite on every core (pytest-xdist); TEST_WORKERS=0 runs it in one process
TEST_WORKERS ?= auto
test: install lint validators
	$(BIN)/python -m pytest -n $(TEST_WORKERS)

demo: install
	$(BIN)/linkc check models/
	mkdir -p out
	$(BIN)/linkc animate models/fourbar.yaml --motion crank --vrml out/fourbar.wrl --gltf out/fourbar.glb
	@echo ""
	@echo "The four-bar's full crank turn (73 frames, 10 s loop):"
	@echo "  $(CURDIR)/out/fourbar.wrl  VRML97: view3dscene out/fourbar.wrl (or any VRML97 viewer)"
	@echo "  $(CURDIR)/out/fourbar.glb  glTF 2.0: drop it on https://gltf-viewer.donmccurdy.com"
	@echo "                             or open it in Blender (File > Import > glTF 2.0)"

schemas: install
	$(BIN)/linkc schema > schemas/linkc-1.schema.json

# every bundled model rendered by linkc view in headless chromium (README shows them)
pictures: install validators
	$(BIN)/python tools/pictures.py --out docs/pictures

bench: install
	$(BIN)/python bench/run.py --write

# the seeded fuzzer of tests/fuzzing.py, long (the test suite runs a few hundred cases)
FUZZ_CASES ?= 4000
FUZZ_SEED ?= 1
fuzz: install
	LINKC_FUZZ_CASES=$(FUZZ_CASES) LINKC_FUZZ_SEED=$(FUZZ_SEED) \
		$(BIN)/python -m pytest tests/test_fuzz_cli.py -q -p no:cacheprovider

clean:
	rm -rf $(VENV) out .pytest_cache .ruff_cache
