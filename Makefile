# oos: `make demo` (the main job) and `make test` (the tests) do all set-up themselves.
# Each step leaves a stamp in .stamps/ and is redone only when its inputs change.

PY      := .venv/bin/python
PIP     := .venv/bin/pip
STAMPS  := .stamps
CPP_SRC := $(shell find cpp -type f) CMakeLists.txt
PY_PKGS := python/oos
PY_SRC  := $(shell find $(PY_PKGS) -name '*.py' -o -name '*.pyi' | sort)

.PHONY: demo demo-fleet test test-cpp test-py lint format-check bench soak faults fuzz clean setup

setup: $(STAMPS)/install

$(STAMPS)/system: tools/setup-system.sh
	@mkdir -p $(STAMPS)
	@bash tools/setup-system.sh
	@touch $@

# Requirements as pyproject.toml lists them (its one list): $(call requires,TABLE.KEY), one a line.
requires = $(PY) -c 'import functools, sys, tomllib; \
  print(*functools.reduce(dict.__getitem__, sys.argv[1].split("."), \
  tomllib.load(open("pyproject.toml", "rb"))), sep="\n")' $(1)

# The build tools: the package is built with --no-build-isolation (no download per build), so
# the build system's requirements, and CMake and Ninja, live in .venv.
$(STAMPS)/venv: $(STAMPS)/system pyproject.toml
	@test -x $(PY) || python3 -m venv .venv
	@echo "setup: installing the build tools into .venv"
	@$(PIP) install -q --disable-pip-version-check --upgrade pip
	@$(call requires,build-system.requires) | $(PIP) install -q --disable-pip-version-check \
	  -r /dev/stdin cmake ninja
	@touch $@

# The package itself (editable) with its dependencies and the dev tools (pyproject.toml's
# `dev` extra): redone when C++ sources change, Python files come or go, or pyproject changes.
$(STAMPS)/install: $(STAMPS)/venv $(CPP_SRC) $(STAMPS)/py-files pyproject.toml
	@echo "setup: building and installing oos (C++ core + Python package)"
	@$(PIP) install -q --disable-pip-version-check --no-build-isolation -e ".[dev]"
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

# The C++ against .clang-format (clang-format from PATH; `apt-get install clang-format`).
format-check:
	@command -v clang-format > /dev/null || { echo "format-check: clang-format not found"; exit 2; }
	@clang-format --dry-run --Werror $(filter %.cpp %.hpp,$(CPP_SRC))

demo: $(STAMPS)/install
	@.venv/bin/oos demo

# Two servicers exchanging a module at once through one ground router, in one network
# namespace per host (as root; local processes elsewhere), one blackout across both.
demo-fleet: $(STAMPS)/install
	@.venv/bin/oos deploy demo

# The benchmarks also compare with a classical planner (pyperplan, bench/other_planners.py).
$(STAMPS)/bench-deps: $(STAMPS)/venv pyproject.toml
	@$(call requires,project.optional-dependencies.bench) | \
	  $(PIP) install -q --disable-pip-version-check -r /dev/stdin
	@touch $@

bench: $(STAMPS)/install $(STAMPS)/bench-deps
	@for b in paper_tables other_planners dispatch record ik workspace random_tasks verify motion link_edges plan_instructions; do \
	  echo "== bench/$$b.py"; $(PY) bench/$$b.py || exit 1; done

soak: $(STAMPS)/install
	@$(PY) -m pytest -q -m soak -p no:cacheprovider

# The fault campaign (bench/faults.py): 200 seeded runs of the real processes under faults,
# about 10 minutes on 2 cores; a table, OUT/results.json and OUT/faults.png in out/faults.
faults: $(STAMPS)/install
	@$(PY) bench/faults.py --runs 200 --seed 1 --jobs 2 --out out/faults

# The telecommand fuzz run (bench/fuzz_tc.py): 10,000 seeded malformed and mutated
# telecommands against a running executive and arm stub, about two minutes; counts per reply
# code and per mutation kind, and a valid goal done afterwards. A 100-case run is a test.
fuzz: $(STAMPS)/install
	@$(PY) bench/fuzz_tc.py --cases 10000 --seed 1

clean:
	rm -rf build $(STAMPS) .venv

FORCE:
