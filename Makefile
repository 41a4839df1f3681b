# startle: `make run` sets up, builds and serves on http://127.0.0.1:8080; `make test` sets
# up, builds and runs every test. With CI=true warnings are errors and tests run under
# AddressSanitizer + UndefinedBehaviorSanitizer in their own build directory.
JOBS ?= $(shell nproc)
ifeq ($(CI),true)
BUILD_DIR ?= build-ci
# -O1 -g1: the optimisation level sanitizers recommend, line tables for their reports, and a
# much faster compile than -O2 -g.
CMAKE_FLAGS ?= -DSTARTLE_WERROR=ON -DSTARTLE_SANITIZE=address,undefined -DCMAKE_BUILD_TYPE=RelWithDebInfo \
	"-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1 -DNDEBUG"
else
BUILD_DIR ?= build
CMAKE_FLAGS ?= -DCMAKE_BUILD_TYPE=RelWithDebInfo
endif

.PHONY: all setup configure build web run test clean fuzz fuzz-build

all: build

setup:
	./scripts/setup.sh

# Ninja, not Make: Make finishes one target before it starts the next, so both cores go idle at
# every library's link and no test compiles before the server links; Ninja schedules objects of
# every target at once. A build directory that an earlier configure made with another generator
# keeps it (CMake refuses to switch generators in place).
GENERATOR = $(if $(wildcard $(1)/CMakeCache.txt),,-G Ninja)

configure:
	cmake -S . -B $(BUILD_DIR) $(call GENERATOR,$(BUILD_DIR)) $(CMAKE_FLAGS)

build: configure
	cmake --build $(BUILD_DIR) -j $(JOBS)

web:
	@if [ -f web/package.json ]; then cd web && npm run --silent build; fi

run: setup build web
	$(BUILD_DIR)/server/startle serve --config config/default.json

# Leak checking is off: OpenCV, fontconfig and espeak-ng keep process-lifetime allocations that
# LeakSanitizer reports as leaks; every other AddressSanitizer/UBSan check stays fatal.
test: setup build web
	cd $(BUILD_DIR) && ASAN_OPTIONS=detect_leaks=0:abort_on_error=0 UBSAN_OPTIONS=print_stacktrace=1 \
		ctest --output-on-failure -j $(JOBS) --timeout 900

# libFuzzer targets (tests/fuzz, see its README): a separate clang build in build-fuzz/; each
# target runs FUZZ_SECONDS on a scratch copy of its seed corpus; non-zero exit on any finding.
FUZZ_SECONDS ?= 600
FUZZ_BUILD_DIR ?= build-fuzz
fuzz-build:
	nice -n 10 cmake -S tests/fuzz -B $(FUZZ_BUILD_DIR) $(call GENERATOR,$(FUZZ_BUILD_DIR)) -DCMAKE_CXX_COMPILER=clang++
	nice -n 10 cmake --build $(FUZZ_BUILD_DIR) -j $(JOBS)

fuzz: setup fuzz-build
	FUZZ_SECONDS=$(FUZZ_SECONDS) FUZZ_BUILD_DIR=$(FUZZ_BUILD_DIR) FUZZ_JOBS=$(JOBS) tests/fuzz/run.sh

clean:
	rm -rf build build-ci build-fuzz
