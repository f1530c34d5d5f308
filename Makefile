# Every target does its own set-up (scripts/setup.sh is idempotent and quick when all is there).
.PHONY: setup build test bench fly clean

setup:
	bash scripts/setup.sh

build: setup
	bash scripts/build.sh

test: build
	bash scripts/run_tests.sh

bench: build
	bash scripts/bench.sh

EPISODES ?= 3
fly: build
	EPISODES=$(EPISODES) bash scripts/fly.sh

clean:
	rm -rf catkin_ws/build catkin_ws/devel
