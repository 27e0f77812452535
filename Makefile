# The two set-up commands of the README, and their parts.
.PHONY: demo test deps build vendor bench bench-navfn protocol sensitivity fuzz soak

deps:
	bash scripts/install-deps.sh

build: deps
	cargo build --release --locked -p nbv-cli

# The main job: a small simulated comparison of the four planners (the
# paper's three and nbv-opt) on the built-in Open world (right starts, high
# noise, 5 runs per start).
demo: build
	target/release/nbv experiment --world open --groups right --noise high --runs 5 --seed 1 --planners nbv,nbv-opt,b3.5,b7 --out out/demo

# Every locked crate in vendor/, for a catkin build without network
# (CMakeLists.txt builds offline from it when it is present).
vendor:
	bash scripts/vendor.sh

# The whole test suite (formatting, lints, Rust tests, catkin build and tests).
test:
	scripts/test.sh

# Criterion benchmarks of the planner core and the OctoMap bridge (not part of the tests).
bench:
	cargo bench -p nbv-core --bench planner
	cargo bench -p nbv-sim --bench mapping

# navfn (move_base's default global planner) on the maps of the core's
# 1000 × 1000 benchmarks, then those benchmarks: the side-by-side figures
# of docs/RESULTS.md. Needs the navigation stack (see scripts/build-navigation.sh).
bench-navfn:
	bash scripts/bench-navfn.sh

# The full protocol of the paper (both worlds, both noise levels, 20 runs):
# the tables of docs/RESULTS.md.
protocol: build
	target/release/nbv experiment --world open --noise both --runs 20 --seed 1 --planners nbv,nbv-opt,b3.5,b7 --out out/protocol/open
	target/release/nbv experiment --world room --noise both --runs 20 --seed 1 --planners nbv,nbv-opt,b3.5,b7 --out out/protocol/room

# The noise-sensitivity study of docs/RESULTS.md: every reading of the
# paper's noise model at every noise level (moved pixels, phantom obstacles,
# the planners' outcomes in both worlds).
sensitivity: build
	target/release/nbv sensitivity --runs 2 --seed 1 --out out/sensitivity

# Fuzzing (nightly toolchain and cargo-fuzz; not part of `make test`): seed
# corpora from maps the project's own mapper writes and from its scenes,
# then each target for FUZZ_SECONDS. Findings land in fuzz/artifacts/.
FUZZ_SECONDS ?= 60
FUZZ_TARGETS ?= ot_reader octomap_message c_abi planner
fuzz: build
	bash scripts/fuzz.sh $(FUZZ_SECONDS) $(FUZZ_TARGETS)

# The endurance run: random goals to the real move_base on the simulator
# node in both worlds with each planner, SOAK_SECONDS in all (an hour by
# default); prints the table of docs/RESULTS.md and fails if a goal is
# lost, memory grows or call times drift. Needs the navigation stack.
SOAK_SECONDS ?= 3600
soak:
	bash scripts/soak.sh $(SOAK_SECONDS)
