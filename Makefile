# The README's two commands: `make demo` and `make test`. Both install what is missing first.
BUILD_DIR ?= build
JOBS ?= 2
OUT ?= out/demo
PACKAGES := cmake g++ make pkg-config libceres-dev libeigen3-dev libgoogle-glog-dev libgflags-dev \
            libopencv-dev libgtest-dev libgmock-dev libmatio-dev zlib1g-dev gnuplot-nox \
            nlohmann-json3-dev libyaml-cpp-dev pybind11-dev python3-dev python3-numpy python3-pytest
SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)

.PHONY: deps build test demo bench fuzz sanitize clean

# Idempotent and quiet: apt-get runs only when a package is missing.
deps:
	@missing=""; for p in $(PACKAGES); do \
	  dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q "install ok installed" || missing="$$missing $$p"; \
	done; \
	if [ -n "$$missing" ]; then \
	  echo "installing:$$missing"; \
	  $(SUDO) env DEBIAN_FRONTEND=noninteractive apt-get update -qq && \
	  $(SUDO) env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends $$missing >/dev/null; \
	fi

# The Python package is built for Debian's interpreter (the one python3-numpy is for).
PYTHON ?= /usr/bin/python3

# The benchmarks are built by `make bench` (the first one turns them on in the build tree):
# `make test` and CI build what the tests run.
$(BUILD_DIR)/CMakeCache.txt: | deps
	cmake -S . -B $(BUILD_DIR) -DCMAKE_BUILD_TYPE=Release -DORIENTRACK_BUILD_BENCH=OFF \
	  $(if $(wildcard $(PYTHON)),-DPython3_EXECUTABLE=$(PYTHON))

build: deps $(BUILD_DIR)/CMakeCache.txt
	cmake --build $(BUILD_DIR) -j$(JOBS)

test: build
	cd $(BUILD_DIR) && ctest --output-on-failure -j$(JOBS)

demo: build
	bash tools/demo.sh $(BUILD_DIR)/bin $(OUT)

bench: deps $(BUILD_DIR)/CMakeCache.txt
	cmake -S . -B $(BUILD_DIR) -DORIENTRACK_BUILD_BENCH=ON >/dev/null
	cmake --build $(BUILD_DIR) -j$(JOBS)
	bash bench/run_all.sh $(BUILD_DIR)/bin

# AddressSanitizer + UndefinedBehaviorSanitizer build and test run (CI runs it too). The
# whole-recording vision solves (SolveVisualInertial.*, EstimateTrajectoryWithCamera.*: Ceres
# numerics on rendered scenes, 2 minutes under the sanitizers) and the motion-blur alignment test
# (192 rendered views, 25 s) and the dropout bridge's (up to 27 alignments per pair, 10 s) run in
# the release tests only; the vision front end, the
# consistency check and the vision CLI run under both. UBSan's alignment and
# null checks are on in the readers (core, io, camera) and the tools only (CMakeLists.txt's
# ORIENTRACK_SANITIZE_NUMERIC: they double the compile time of the template-heavy modules).
SANITIZE_EXCLUDE_SOLVES := SolveVisualInertial\.|EstimateTrajectoryWithCamera\.
SANITIZE_EXCLUDE := ^($(SANITIZE_EXCLUDE_SOLVES)|AlignPhotometrically\.ModelsTheMotionBlur|BridgeSegmentBreaks\.)
sanitize: deps
	cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=None "-DCMAKE_CXX_FLAGS=-O1 -DNDEBUG" -DORIENTRACK_SANITIZE=ON -DORIENTRACK_BUILD_BENCH=OFF \
	  -DORIENTRACK_BUILD_PYTHON=OFF
	cmake --build build-asan -j$(JOBS)
	cd build-asan && ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 ctest --output-on-failure -j$(JOBS) \
	  -E '$(SANITIZE_EXCLUDE)'

# libFuzzer targets (clang), each run for FUZZ_SECONDS from its committed seed corpus.
FUZZ_SECONDS ?= 60
FUZZ_PACKAGES := clang libclang-rt-14-dev
fuzz: deps
	@missing=""; for p in $(FUZZ_PACKAGES); do \
	  dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q "install ok installed" || missing="$$missing $$p"; \
	done; \
	if [ -n "$$missing" ]; then \
	  echo "installing:$$missing"; \
	  $(SUDO) env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends $$missing >/dev/null; \
	fi
	CC=clang CXX=clang++ cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=None -DCMAKE_CXX_FLAGS=-O1 -DORIENTRACK_FUZZ=ON \
	  -DORIENTRACK_BUILD_TESTS=OFF -DORIENTRACK_BUILD_BENCH=OFF -DORIENTRACK_BUILD_PYTHON=OFF
	cmake --build build-fuzz -j$(JOBS) --target pickle_fuzzer csv_fuzzer json_fuzzer mat_fuzzer yaml_fuzzer
	bash fuzz/run.sh build-fuzz/bin $(FUZZ_SECONDS)

clean:
	rm -rf $(BUILD_DIR) build-asan build-fuzz out
