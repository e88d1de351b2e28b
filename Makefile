# The front door: `make demo` and `make test` install what is missing, build and run.
BUILD ?= build
BUILD_TYPE ?= Release
JOBS ?= $(shell nproc)
CMAKE_FLAGS ?=
SIMSLAM := $(BUILD)/bin/simslam
DEMO_OUT ?= demo_out

.PHONY: all deps configure build demo test bench format sanitize clean train-depth fuzz

all: build

deps:
	@tools/install-deps.sh

configure: deps
	@cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=$(BUILD_TYPE) $(CMAKE_FLAGS) >/dev/null

build: configure
	@cmake --build $(BUILD) -j$(JOBS)

# The main job on the embedded default scene; each pipeline stage extends it.
demo: build
	@tools/demo.sh $(SIMSLAM) $(DEMO_OUT)

test: build
	@cd $(BUILD) && ctest --output-on-failure -j$(JOBS) -LE bench

# Renders the data and trains the shipped depth network on the CPU, then
# writes depth/models/fastdepth_sim.onnx and its test fixtures (docs/depth.md).
train-depth: build
	@nice -n 19 /usr/bin/python3 tools/train_depth.py --simslam $(SIMSLAM) --fixtures tests/depth/data \
		--report depth/models/train_report.json

# Benchmarks measure a build for this machine's CPU, in its own folder:
# SIMSLAM_ARCH=native writes the same bytes as the default build, only
# faster. `make bench BENCH_ARCH=x86-64-v2` measures the default build.
BENCH_ARCH ?= native
bench: deps
	@cmake -S . -B build-bench -DCMAKE_BUILD_TYPE=$(BUILD_TYPE) -DSIMSLAM_ARCH=$(BENCH_ARCH) \
		-DSIMSLAM_BUILD_TESTS=OFF $(CMAKE_FLAGS) >/dev/null
	@cmake --build build-bench -j$(JOBS)
	@tools/bench.sh build-bench

# Debug build with ASan+UBSan in its own folder, then the tests under it.
# ASan's fast unwinder on purpose: the slow one deadlocks llvmpipe (OSMesa),
# and tools/lsan.supp matches fast stacks. A UBSan report fails its test.
sanitize sanitize-ci: export LSAN_OPTIONS = suppressions=$(CURDIR)/tools/lsan.supp
sanitize sanitize-ci: export ASAN_OPTIONS = fast_unwind_on_malloc=1
sanitize sanitize-ci: export UBSAN_OPTIONS = print_stacktrace=1:halt_on_error=1
sanitize:
	@$(MAKE) test BUILD=build-asan BUILD_TYPE=Debug CMAKE_FLAGS="-DSIMSLAM_SANITIZE=ON -DSIMSLAM_BUILD_BENCH=OFF"

# The subset of `make sanitize` sized for CI (docs/sanitize.md): only these
# test binaries are built and run: the modules' (the readers, Embree ray
# casting, the suite's backends), the OSMesa renderer's (Debug+ASan renders
# the rest of renderer/ too slowly for CI: minutes per test) and generate's
# pipeline with its failure paths (where the whole run found a leak).
SANITIZE_CI_MODULES ?= core raycast suite
SANITIZE_CI_TARGETS = $(foreach m,$(SANITIZE_CI_MODULES),$(patsubst tests/$(m)/%_test.cc,test_$(m)_%,$(wildcard tests/$(m)/*_test.cc))) \
	$(patsubst tests/renderer/%_test.cc,test_renderer_%,$(wildcard tests/renderer/osmesa_*_test.cc)) test_sim_generate
.PHONY: sanitize-ci test-slurm
sanitize-ci: deps
	@cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=Debug -DSIMSLAM_SANITIZE=ON -DSIMSLAM_BUILD_BENCH=OFF $(CMAKE_FLAGS) >/dev/null
	@cmake --build build-asan -j$(JOBS) --target $(SANITIZE_CI_TARGETS)
	@cd build-asan && ctest --output-on-failure -j$(JOBS) -L '^($(subst $() ,|,$(strip $(SANITIZE_CI_MODULES))))$$'
	@cd build-asan && ctest --output-on-failure -j$(JOBS) -R '^Osmesa'
	@cd build-asan && ctest --output-on-failure -j$(JOBS) -R '^Generate(Calibration|Geometry)?Test\.'

# The one-node Slurm proof (docs/slurm.md): a local slurmctld + slurmd, a
# sharded generate and a suite through it; cleans up after itself.
test-slurm: build
	@tools/slurm_local.sh --simslam $(SIMSLAM) --suite tests/slurm/suite.yaml

# libFuzzer targets of fuzz/ in a clang build (build-fuzz), each run for
# FUZZ_SECONDS on its seed corpus, FUZZ_JOBS at a time (docs/fuzzing.md).
FUZZ_SECONDS ?= 60
FUZZ_JOBS ?= 2
fuzz: deps
	@tools/fuzz.sh build-fuzz $(FUZZ_SECONDS) $(FUZZ_JOBS)

format:
	@git ls-files '*.cc' '*.h' | xargs clang-format -i

clean:
	rm -rf $(BUILD) build-asan build-bench build-fuzz $(DEMO_OUT)
