# Two commands set everything up on a fresh Debian 12 machine:
#   make demo   install missing deps, configure, build into build/, run the main job
#   make test   same set-up, then run every ctest test (output shown on failure)
BUILD_DIR ?= build
JOBS ?= $(shell nproc)
CMAKE_FLAGS ?=

.PHONY: all deps configure build demo smoke test clean

all: build

deps:
	@./deploy/install-deps.sh

configure: deps
	@cmake -S . -B $(BUILD_DIR) -DCMAKE_BUILD_TYPE=Release $(CMAKE_FLAGS) > /dev/null

build: configure
	@cmake --build $(BUILD_DIR) -j$(JOBS)

# One full simulated insertion over DDS (14 processes, the console on http://127.0.0.1:8080/); prints the phases and the targeting error.
demo: build
	./$(BUILD_DIR)/bin/nsteer launch launch_configs/sim_gelatin.yaml

smoke: build
	./$(BUILD_DIR)/bin/nsteer launch launch_configs/smoke.yaml --duration 10

test: build
	cd $(BUILD_DIR) && ctest --output-on-failure -j$(JOBS) --timeout 600

clean:
	rm -rf $(BUILD_DIR)
