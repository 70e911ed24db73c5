# oos: `make demo` (the main job) and `make test` (the tests) do all set-up themselves.
# Each step leaves a stamp in .stamps/ and is redone only when its inputs change.

PY      := .venv/bin/python
PIP     := .venv/bin/pip
STAMPS  := .stamps
CPP_SRC := $(shell find cpp -type f) CMakeLists.txt
PY_PKGS := python/oos
PY_SRC  := $(shell find $(PY_PKGS) -name '*.py' -o -name '*.pyi' | sort)

.PHONY: demo test test-cpp test-py lint bench soak clean setup

setup: $(STAMPS)/install

$(STAMPS)/system: tools/setup-system.sh
	@mkdir -p $(STAMPS)
	@bash tools/setup-system.sh
	@touch $@

$(STAMPS)/venv: $(STAMPS)/system pyproject.toml
	@test -x $(PY) || python3 -m venv .venv
	@echo "setup: installing Python packages into .venv"
	@$(PIP) install -q --disable-pip-version-check --upgrade pip
	@$(PIP) install -q --disable-pip-version-check scikit-build-core pybind11 cmake ninja \
	  numpy pyyaml msgspec "eclipse-zenoh>=1,<2" mcap foxglove-sdk matplotlib rich \
	  pytest hypothesis mypy ruff types-PyYAML jsonschema
	@touch $@

# The package itself (editable): rebuilt when C++ sources change or Python files come or go.
$(STAMPS)/install: $(STAMPS)/venv $(CPP_SRC) $(STAMPS)/py-files
	@echo "setup: building and installing oos (C++ core + Python packages)"
	@$(PIP) install -q --disable-pip-version-check --no-build-isolation --no-deps -e .
	@touch $@

# A file listing the Python modules: changes only when one is added or removed.
$(STAMPS)/py-files: FORCE
	@mkdir -p $(STAMPS)
	@echo "$(PY_SRC)" > $@.new
	@cmp -s $@.new $@ && rm $@.new || mv $@.new $@

build/ctest/build.ninja: $(STAMPS)/venv CMakeLists.txt cpp/kin_core/CMakeLists.txt cpp/kin_core/tests/CMakeLists.txt
	@.venv/bin/cmake -S . -B build/ctest -G Ninja -DOOS_BUILD_TESTS=ON -DOOS_BUILD_PYTHON=OFF \
	  -DCMAKE_BUILD_TYPE=Release -DCMAKE_MAKE_PROGRAM=$(CURDIR)/.venv/bin/ninja > /dev/null

test-cpp: build/ctest/build.ninja
	@.venv/bin/cmake --build build/ctest
	@cd build/ctest && ../../.venv/bin/ctest --output-on-failure

test-py: $(STAMPS)/install
	@$(PY) -m pytest -q

test: test-cpp test-py

lint: $(STAMPS)/install
	@.venv/bin/ruff check .
	@.venv/bin/ruff format --check .
	@.venv/bin/mypy

demo: $(STAMPS)/install
	@.venv/bin/oos demo

# The benchmarks also compare with a classical planner (pyperplan, bench/other_planners.py).
$(STAMPS)/bench-deps: $(STAMPS)/venv
	@$(PIP) install -q --disable-pip-version-check "pyperplan>=2.1"
	@touch $@

bench: $(STAMPS)/install $(STAMPS)/bench-deps
	@for b in bench/*.py; do echo "== $$b"; $(PY) $$b || exit 1; done

soak: $(STAMPS)/install
	@$(PY) -m pytest -q -m soak -p no:cacheprovider

clean:
	rm -rf build $(STAMPS) .venv

FORCE:
