# wardfleet: the two commands of the README, and the developer targets of DEVELOPERS.md.
#   make run        install what is missing, build (Release), run the main job (the fleet demo)
#   make test       install what is missing, build (Release), run the whole suite
#   make package    the Debian package build/wardfleet_<version>_amd64.deb (DEVELOPERS.md)
#   make package-check  as root: install it on a bare Debian 12 root and check it there
#   make test-asan  the suite under AddressSanitizer + UndefinedBehaviorSanitizer (build-asan/),
#                   without the real-time end-to-end tests (label e2e: the cycle cannot keep its
#                   period there) and the 30-job wards (label long: past the timeout there)

JOBS ?= $(shell nproc)
CMAKE_FLAGS ?=
# configure DIR FLAGS: a new build tree gets Ninja (deps has installed it by the time the recipe
# runs, which is why the choice is made in the recipe and not when make reads this file); a tree
# already configured keeps the generator it has, since CMake refuses to change it.
configure = cmake -S . -B $(1) $$([ -f $(1)/CMakeCache.txt ] || echo "-G Ninja") $(2)

.PHONY: all deps build run test test-asan bench package package-check format clean

all: build

deps:
	./scripts/install-deps.sh

build: deps
	$(call configure,build,-DCMAKE_BUILD_TYPE=Release $(CMAKE_FLAGS))
	./scripts/check-deps.sh build
	cmake --build build -j $(JOBS)
	./scripts/check-deps.sh build --headers

run: build
	./build/wardfleet demo --duration 60 --out results

# The suite in two runs: everything but the end-to-end tests, a test per core; then the end-to-end
# tests (label e2e: serve and sim as processes in real time, about a quarter of a core each), three
# at a time, alone, so that nothing busy takes the cycle's period from them. Both always run; the
# target fails when either did.
E2E_JOBS ?= 3
test: build
	@status=0; \
	ctest --test-dir build --output-on-failure -j $(JOBS) -LE e2e || status=1; \
	ctest --test-dir build --output-on-failure -j $(E2E_JOBS) -L e2e || status=1; \
	exit $$status

test-asan: deps
	$(call configure,build-asan,-DCMAKE_BUILD_TYPE=RelWithDebInfo -DWARDFLEET_SANITIZE=ON \
	  -DWARDFLEET_BUILD_BENCH=OFF $(CMAKE_FLAGS))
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

# The Debian package (README, "Install on a server"): build/wardfleet_<version>_amd64.deb.
package: build
	cd build && cpack -G DEB

# As root: installs the package on a bare Debian 12 root of its own that has nothing else, checks
# the configuration and the unit there (scripts/package-check.sh). Not part of `make test`.
package-check: package
	./scripts/package-check.sh build

format:
	git ls-files '*.cpp' '*.hpp' | xargs clang-format -i

clean:
	rm -rf build build-asan
