# wardfleet: the two commands of the README, and the developer targets of DEVELOPERS.md.
#   make run        install what is missing, build (Release), run the main job (the fleet demo)
#   make test       install what is missing, build (Release), run the whole suite
#   make test-asan  the suite under AddressSanitizer + UndefinedBehaviorSanitizer (build-asan/),
#                   without the real-time end-to-end tests (label e2e: the cycle cannot keep its
#                   period there) and the 30-job wards (label long: past the timeout there)

JOBS ?= $(shell nproc)
CMAKE_FLAGS ?=
GENERATOR := $(shell command -v ninja >/dev/null 2>&1 && echo "-G Ninja")

.PHONY: all deps build run test test-asan bench format clean

all: build

deps:
	./scripts/install-deps.sh

build: deps
	cmake -S . -B build $(GENERATOR) -DCMAKE_BUILD_TYPE=Release $(CMAKE_FLAGS)
	cmake --build build -j $(JOBS)

run: build
	./build/wardfleet demo --duration 60 --out results

test: build
	ctest --test-dir build --output-on-failure -j $(JOBS)

test-asan: deps
	cmake -S . -B build-asan $(GENERATOR) -DCMAKE_BUILD_TYPE=RelWithDebInfo -DWARDFLEET_SANITIZE=ON \
	  -DWARDFLEET_BUILD_BENCH=OFF $(CMAKE_FLAGS)
	cmake --build build-asan -j $(JOBS)
	ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
	  LSAN_OPTIONS=suppressions=$(CURDIR)/tests/lsan.supp:print_suppressions=0 \
	  ctest --test-dir build-asan --output-on-failure -j $(JOBS) -LE "e2e|long"

bench: build
	./build/bench/bench_controller
	./build/bench/bench_qp
	./build/bench/bench_map --benchmark_filter=/10
	./build/bench/bench_planner
	./build/bench/bench_server
	./build/bench/bench_jobs

format:
	git ls-files '*.cpp' '*.hpp' | xargs clang-format -i

clean:
	rm -rf build build-asan
