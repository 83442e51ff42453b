# twintex: `make` builds (Release), `make test` builds and runs the tests, `make demo` runs the
# main job on the built-in scene. Every target installs missing Debian packages first.
BUILD ?= build
JOBS ?= $(shell nproc)

.PHONY: all deps build test demo bench clean

all: build

deps:
	@bash scripts/install-deps.sh

build: deps
	@cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release >/dev/null
	@cmake --build $(BUILD) -j $(JOBS)

test: build
	@cd $(BUILD) && ctest --output-on-failure -j $(JOBS)

# The demo: a synthetic building with ground truth (generated, no download), its summary, and
# the evaluation table of the ground-truth "oracle" model (the proxy textured with the true
# plane textures: the upper bound). With #4, `twintex texture` slots in before `eval`.
demo: build
	@$(BUILD)/bin/twintex synth --preset building --seed 1 --out demo/building --overwrite
	@$(BUILD)/bin/twintex info demo/building
	@$(BUILD)/bin/twintex eval demo/building --model demo/building/gt/oracle.glb \
	  --gt demo/building/gt --out demo/building/oracle_metrics.json --renders demo/building/renders
	@echo "demo: scene in demo/building, oracle model demo/building/gt/oracle.glb, metrics demo/building/oracle_metrics.json"

bench: build
	@bash bench/run.sh

clean:
	rm -rf $(BUILD) demo
