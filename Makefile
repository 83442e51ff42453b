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

# The demo: a synthetic building with ground truth (generated, no download), textured from
# its photos without the held-out ones, then evaluated on those (and against the ground truth).
demo: build
	@$(BUILD)/bin/twintex synth --preset building --seed 1 --out demo/building --overwrite
	@$(BUILD)/bin/twintex texture demo/building --exclude-views demo/building/holdout.txt \
	  --out demo/textured --overwrite --report
	@$(BUILD)/bin/twintex eval demo/building --model demo/textured/model.glb \
	  --holdout demo/building/holdout.txt --gt demo/building/gt \
	  --out demo/textured/eval/metrics.json --renders demo/textured/eval/renders
	@$(BUILD)/bin/twintex report demo/textured
	@echo "demo: model demo/textured/model.glb (and model.obj), report demo/textured/report.html and report.json, metrics demo/textured/eval/metrics.json; look at it with: $(BUILD)/bin/twintex view demo/textured"

bench: build
	@bash bench/run.sh

clean:
	rm -rf $(BUILD) demo
