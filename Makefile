# The two set-up commands of the README, and their parts.
.PHONY: demo test deps build bench

deps:
	scripts/install-deps.sh

build: deps
	cargo build --release --locked -p nbv-cli

# The main job.
demo: build
	target/release/nbv demo

# The whole test suite (formatting, lints, Rust tests, catkin build and tests).
test:
	scripts/test.sh

# Criterion benchmarks of the planner core (not part of the tests).
bench:
	cargo bench -p nbv-core --bench planner
