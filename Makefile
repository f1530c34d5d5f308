# Every target does its own set-up (scripts/setup.sh is idempotent and quick when all is there).
.PHONY: setup build test bench fly train clean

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

# Fast-path training (scripts/train.sh): trainer + WORKERS rollout workers of ENVS corridors each.
VARIANT ?= dual
STEPS ?= 3000000
WORKERS ?= 2
ENVS ?= 8
LAYOUTS ?= 0-5
train: build
	VARIANT=$(VARIANT) STEPS=$(STEPS) WORKERS=$(WORKERS) ENVS=$(ENVS) LAYOUTS=$(LAYOUTS) bash scripts/train.sh

clean:
	rm -rf catkin_ws/build catkin_ws/devel
