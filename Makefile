# Entry points: `make demo` runs the main job on the built-in hand, `make test` runs the tests.
MAKEFLAGS += --no-print-directory
BUILD ?= build
JOBS ?= $(shell nproc)
OUT ?= demo-out
# The sanitizer build (clang, AddressSanitizer + UBSan) that also holds the fuzz targets.
ASAN_BUILD ?= build-asan
FUZZ_SECONDS ?= 20
# Sanitizer runtime options for the suite and the fuzzers (docs/errors.md).
SAN_ENV = ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:detect_stack_use_after_return=0 \
          LSAN_OPTIONS=suppressions=$(CURDIR)/tests/sanitizers/lsan.supp:print_suppressions=0 \
          UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
          HANDVDB_SANITIZED=1

.PHONY: all deps configure build test test-fast test-all configure-asan build-asan test-asan fuzz demo \
        bench clean format format-check

all: build

deps:
	@bash tools/install-deps.sh

configure: deps
	@cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release >/dev/null

build: configure
	@cmake --build $(BUILD) -j$(JOBS)

# What CI runs (.ci/run): the Release suite, then the whole suite again under AddressSanitizer +
# UBSan (a separate clang build), then every fuzz target for FUZZ_SECONDS (docs/errors.md).
test: test-fast test-asan fuzz

# The Release suite.
test-fast: build
	cd $(BUILD) && ctest --output-on-failure -j$(JOBS)

# The same as `test` (kept for habit).
test-all: test

configure-asan: deps
	@cmake -S . -B $(ASAN_BUILD) -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER=clang++ \
	  -DCMAKE_CXX_FLAGS_RELEASE="-O2 -DNDEBUG" -DHANDVDB_SANITIZE=ON -DHANDVDB_FUZZ=ON \
	  -DHANDVDB_BENCH=OFF >/dev/null

build-asan: configure-asan
	@cmake --build $(ASAN_BUILD) -j$(JOBS)

test-asan: build-asan
	cd $(ASAN_BUILD) && $(SAN_ENV) ctest --output-on-failure -j$(JOBS)

fuzz: build-asan
	@$(SAN_ENV) bash tests/fuzz/run.sh $(ASAN_BUILD) $(FUZZ_SECONDS) $(JOBS)

demo: build
	$(BUILD)/handvdb demo --out-dir $(OUT)

bench: build
	$(BUILD)/handvdb-bench

CLANG_FORMAT_FOUND = command -v clang-format >/dev/null || \
    { echo "make: clang-format not found (apt-get install clang-format)" >&2; exit 1; }

format:
	@$(CLANG_FORMAT_FOUND)
	clang-format -i $$(git ls-files '*.h' '*.cpp')

format-check:
	@$(CLANG_FORMAT_FOUND)
	clang-format --dry-run --Werror $$(git ls-files '*.h' '*.cpp')

clean:
	rm -rf $(BUILD) $(ASAN_BUILD)
