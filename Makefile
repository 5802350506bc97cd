# Two commands: `make demo` and `make test`. Both install missing packages first.
MAKEFLAGS += --no-print-directory
BUILD ?= build
JOBS ?= $(shell nproc)
CMAKE_FLAGS ?=

.PHONY: setup configure build demo test sanitize bench fuzz clean python-install

setup:
	@bash scripts/setup.sh

$(BUILD)/CMakeCache.txt:
	@cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release $(CMAKE_FLAGS) >/dev/null

configure: setup $(BUILD)/CMakeCache.txt

# Quiet unless it fails: the full log is kept in $(BUILD)/build.log and printed on failure.
build: configure
	@echo "build: $(BUILD)/ (log: $(BUILD)/build.log)"
	@cmake --build $(BUILD) -j $(JOBS) >$(BUILD)/build.log 2>&1 || { cat $(BUILD)/build.log; echo "build failed" >&2; exit 1; }

demo: build
	@bash scripts/demo.sh $(BUILD)

test: build
	@cd $(BUILD) && ctest --output-on-failure -j $(JOBS) -LE slow

# The unit, render and scenario tests again under ASan + UBSan + LSan (RelWithDebInfo, own tree;
# ~12 min to build on 2 cores; without libtorch and the Python module: neither is sanitized). Leaks Mesa
# keeps until exit are suppressed in tests/lsan.supp.
sanitize: setup
	@cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSIMIP_SANITIZE=ON -DSIMIP_WITH_TORCH=OFF -DSIMIP_WITH_PYTHON=OFF >/dev/null
	@cmake --build build-asan -j $(JOBS)
	@cd build-asan && ASAN_OPTIONS=detect_leaks=1 LSAN_OPTIONS=suppressions=$(CURDIR)/tests/lsan.supp \
	  UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
	  ctest --output-on-failure -j $(JOBS) -L 'unit|render|scenario'

# `import simip` from any folder for PYTHON (default python3; the module's CPython version).
PYTHON ?= python3
python-install: build
	@bash scripts/python_install.sh $(BUILD) $(PYTHON)

bench: build
	@bash scripts/bench.sh $(BUILD)

clean:
	rm -rf $(BUILD) build-fuzz build-asan
