# The two commands of the README:
#   make demo   installs what is missing, builds, runs the pipeline on the bundled sample bag
#               and writes output/composite.mp4 (plus per-stage stats)
#   make test   installs what is missing, builds, runs every test (ctest summary last)
# Both work as root on a fresh Debian 12 machine.
SHELL := /bin/bash
BUILD ?= build
JOBS ?= $(shell nproc)
BAG ?= $(CURDIR)/bags/walker.bag
OUTPUT ?= $(CURDIR)/output
# Debian's ROS must run with the system python, whatever a user's PATH puts first.
export PATH := /usr/bin:/bin:$(PATH)

.PHONY: deps build demo test tests clean

deps:
	@bash scripts/install_deps.sh

$(BUILD)/Makefile: CMakeLists.txt
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release -DPYTHON_EXECUTABLE=/usr/bin/python3

build: deps $(BUILD)/Makefile
	cmake --build $(BUILD) -- -j$(JOBS)

demo: build
	bash scripts/run_demo.sh "$(BAG)" "$(OUTPUT)" "$(BUILD)"

tests: build
	cmake --build $(BUILD) --target tests -- -j$(JOBS)

test: tests
	bash scripts/run_tests.sh "$(BUILD)"

clean:
	rm -rf $(BUILD)
