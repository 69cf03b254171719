# tools/: host command-line programs.
BENCH_BIN := $(BUILD)/bench

# The fixed-point variant joins the benchmark once cardan_fixed.h exists.
BENCH_DEFS := $(if $(and $(wildcard cardan/cardan_fixed.h),$(wildcard cardan/cardan_fixed_host.h)),-DBENCH_FIXED,)

$(BENCH_BIN): tools/bench.c $(LIBCARDAN)
	@mkdir -p $(dir $@)
	$(CC) $(HOST_CFLAGS) $(BENCH_DEFS) -Icardan $< $(LIBCARDAN) -lm -o $@

# make bench: median ns per extraction and ratio to the naive formulas
# (BENCH_N rotations, BENCH_ROUNDS rounds), then the instruction counts on the
# Cortex-M4F and M0 (make bench-target, tools/qemu/qemu.mk) where QEMU and the
# Arm toolchain are installed (make deps installs them), else a SKIP line.
BENCH_N ?= 1000000
BENCH_ROUNDS ?= 7
bench: $(BENCH_BIN)
	$(BENCH_BIN) $(BENCH_N) $(BENCH_ROUNDS)
	@missing=""; \
	for t in $(QEMU_ARM) $(TARGET_CC); do \
	  command -v $$t >/dev/null 2>&1 || missing="$$missing $$t"; \
	done; \
	if [ -z "$$missing" ]; then \
	  $(MAKE) --no-print-directory bench-target; \
	else \
	  echo "SKIP bench-target:$$missing not installed (make deps installs them)"; \
	fi

# make run: the main job, a simulated two-sensor node over a gait cycle decoded by the
# consumer (run-sim, tools/sim.mk); make demo: the tracker through the CLI alone.
run: run-sim
demo: $(CLI_BIN)
	@tools/demo.sh $(CLI_BIN)
