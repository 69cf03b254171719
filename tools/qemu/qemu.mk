# tools/qemu/: Cortex-M runs under QEMU: make test-target, make bench-target (issue 7).
#
# The board layer (firmware/target/: startup, vector table, linker scripts,
# semihosting console and exit) turns a C99 program using target.h into an
# image for two QEMU machines: mps2-an386 (Cortex-M4F, hard float) and
# microbit (nRF51, Cortex-M0, soft float).  Images link newlib-nano's libc
# and libm (memcpy, sinf/cosf, the naive formulas) but no syscalls and no
# heap.  Other parts add images with the same rules: objects of CPU <cpu>
# come from $(TGT)/<cpu>/obj/<path>.o, an image $(TGT)/<cpu>/<name>.elf is
# linked from TARGET_BOARD_OBJS_<cpu> plus the prerequisites listed for it.
#
# make test-target (one of TEST_EXTRA): host_tests/target/test_target.sh: the cardan tests
# (target_cardan) and the node loop on the mock HAL with the BNO055 model (target_node) on
# both CPUs, compared with the host runs.
# make bench-target: instruction counts by the TCG plugin tools/qemu/insn_count.c: one
# extraction (bench_cardan) and one whole node_step per sample (bench_node).

TEST_DEPS += qemu-system-arm gcc-arm-none-eabi binutils-arm-none-eabi libnewlib-arm-none-eabi
TEST_EXTRA += test-target
.PHONY: test-target bench-target target-images

TARGET_CC ?= arm-none-eabi-gcc
TARGET_PREFIX := $(patsubst %gcc,%,$(TARGET_CC))
TARGET_SIZE := $(TARGET_PREFIX)size
TARGET_NM := $(TARGET_PREFIX)nm
QEMU_ARM ?= qemu-system-arm
TGT := $(BUILD)/target

TARGET_CPU_m4f := -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16
TARGET_CPU_m0 := -mcpu=cortex-m0 -mthumb -mfloat-abi=soft
TARGET_LD_m4f := mps2_an386.ld
TARGET_LD_m0 := microbit.ld
TARGET_MACHINE_m4f := mps2-an386
TARGET_MACHINE_m0 := microbit
# The library's own flags (LIB_CFLAGS: -ffp-contract=off -fno-math-errno) plus
# sections for --gc-sections, a stack-usage file (.su) and a call graph with
# frame sizes (.ci, read by tools/qemu/stack-depth.awk) per object.
TARGET_CFLAGS := -std=c99 $(WARN) -O2 -g $(FPFLAGS) -ffunction-sections -fdata-sections \
	-fstack-usage -fcallgraph-info=su -Icardan -Ifirmware/target
TARGET_LDFLAGS := -nostartfiles --specs=nano.specs -Lfirmware/target -Wl,--gc-sections

TARGET_BOARD_SRCS := firmware/target/startup.c firmware/target/semihost.c \
	firmware/target/target_print.c firmware/target/bench_marker.c \
	firmware/target/stack_paint.c
TARGET_BOARD_HDRS := firmware/target/target.h
TARGET_BOARD_LDS := firmware/target/target_sections.ld firmware/target/mps2_an386.ld \
	firmware/target/microbit.ld
TARGET_BOARD_OBJS_m4f := $(TARGET_BOARD_SRCS:%.c=$(TGT)/m4f/obj/%.o)
TARGET_BOARD_OBJS_m0 := $(TARGET_BOARD_SRCS:%.c=$(TGT)/m0/obj/%.o)
.SECONDARY: $(TARGET_BOARD_OBJS_m4f) $(TARGET_BOARD_OBJS_m0)

# Compile rules, one per CPU (target-specific TARGET_DEFS for per-image macros).
$(TGT)/m4f/obj/%.o: %.c $(TARGET_BOARD_HDRS) $(CARDAN_HDRS) cardan/cardan_impl.inc
	@mkdir -p $(dir $@)
	$(TARGET_CC) $(TARGET_CPU_m4f) $(TARGET_CFLAGS) $(TARGET_DEFS) -c $< -o $@
$(TGT)/m0/obj/%.o: %.c $(TARGET_BOARD_HDRS) $(CARDAN_HDRS) cardan/cardan_impl.inc
	@mkdir -p $(dir $@)
	$(TARGET_CC) $(TARGET_CPU_m0) $(TARGET_CFLAGS) $(TARGET_DEFS) -c $< -o $@

# Link rules: every .o prerequisite goes in, board objects included.
$(TGT)/m4f/%.elf: $(TARGET_BOARD_OBJS_m4f) $(TARGET_BOARD_LDS)
	$(TARGET_CC) $(TARGET_CPU_m4f) $(TARGET_LDFLAGS) -T$(TARGET_LD_m4f) \
	  -Wl,-Map=$(@:.elf=.map) $(filter %.o,$^) -lm -o $@
$(TGT)/m0/%.elf: $(TARGET_BOARD_OBJS_m0) $(TARGET_BOARD_LDS)
	$(TARGET_CC) $(TARGET_CPU_m0) $(TARGET_LDFLAGS) -T$(TARGET_LD_m0) \
	  -Wl,-Map=$(@:.elf=.map) $(filter %.o,$^) -lm -o $@

# The images of make test-target.
TARGET_FLOAT_SRCS := cardan/cardan_seq.c cardan/cardan_float.c cardan/cardan_fixed.c
TARGET_FIXED_SRCS := cardan/cardan_seq.c cardan/cardan_fixed.c
$(TGT)/m4f/target_cardan.elf: $(TGT)/m4f/obj/host_tests/target/target_cardan.o \
	$(TARGET_FLOAT_SRCS:%.c=$(TGT)/m4f/obj/%.o)
$(TGT)/m0/target_cardan.elf: $(TGT)/m0/obj/host_tests/target/target_cardan.o \
	$(TARGET_FIXED_SRCS:%.c=$(TGT)/m0/obj/%.o)
$(TGT)/m0/obj/host_tests/target/target_cardan.o: TARGET_DEFS := -DTARGET_CARDAN_FIXED_ONLY
TARGET_CHECK_HDRS := host_tests/target/target_check.h
$(foreach c,m4f m0,$(TGT)/$(c)/obj/host_tests/target/target_cardan.o \
	$(TGT)/$(c)/obj/host_tests/target/target_node.o): $(TARGET_CHECK_HDRS)
$(TGT)/m4f/target_exit_probe.elf: $(TGT)/m4f/obj/host_tests/target/target_exit_probe.o
$(TGT)/m0/target_exit_probe.elf: $(TGT)/m0/obj/host_tests/target/target_exit_probe.o
$(TGT)/m4f/target_count_probe.elf: $(TGT)/m4f/obj/host_tests/target/target_count_probe.o
$(TGT)/m0/target_count_probe.elf: $(TGT)/m0/obj/host_tests/target/target_count_probe.o

# The node loop on the mock HAL with the BNO055 model (host_tests/target/target_node.c):
# the same sources on both CPUs.  The M0 image is the fixed-only node (NODE_FIXED_ONLY, the
# build of the STM32G0B1 image; canp.c keeps its float decoder for the test's own checks) with
# hal_mock_can's buffers cut to 8 + 8 frames (its 64 + 64, 10.2 KiB, do not fit the
# microbit's 16 KiB RAM beside the rest); its host reference is target_node_fixed, the same
# program built against the fixed-only node.
TNODE_LIB_SRCS := cardan/cardan_seq.c cardan/cardan_float.c cardan/cardan_fixed.c \
	firmware/canp.c firmware/node.c firmware/node_source_bno055.c firmware/bno055.c \
	firmware/bno055_model.c hal/common/hal_status.c hal/common/hal_storage_record.c \
	hal/mock/hal_mock_clock.c hal/mock/hal_mock_i2c.c hal/mock/hal_mock_storage.c \
	host_tests/target/target_node_fx.c
TNODE_EMPTY :=
TNODE_SPACE := $(TNODE_EMPTY) $(TNODE_EMPTY)
TNODE_COMMA := ,
TNODE_LIB_SRCS_m4f := $(TNODE_LIB_SRCS) hal/mock/hal_mock_can.c
TNODE_LIB_SRCS_m0 := $(TNODE_LIB_SRCS) hal/mock/hal_mock_can.c
TNODE_M0_DEFS := -DNODE_FIXED_ONLY -DHAL_MOCK_CAN_CAPTURE=8u -DHAL_MOCK_CAN_RXQ=8u
TNODE_HDRS := $(NODE_HDRS) $(FIRMWARE_HDRS) $(BNO055_HDRS) $(BNO055_MODEL_HDRS) $(HAL_HDRS) \
	$(HAL_MOCK_HDRS) host_tests/target/target_node_fx.h host_tests/test_quat.h
TNODE_INC := -Ifirmware -Ihal/include -Ihal/mock -Ihost_tests/target -Ihost_tests
TNODE_OBJS_m4f := $(TNODE_LIB_SRCS_m4f:%.c=$(TGT)/m4f/obj/%.o)
TNODE_OBJS_m0 := $(TNODE_LIB_SRCS_m0:%.c=$(TGT)/m0/obj/%.o)
TNODE_MAIN_OBJS := $(foreach c,m4f m0,$(foreach p,target_node bench_node,\
	$(TGT)/$(c)/obj/host_tests/target/$(p).o))
TNODE_ALL_OBJS := $(filter-out %/cardan_seq.o %/cardan_float.o %/cardan_fixed.o,\
	$(TNODE_OBJS_m4f) $(TNODE_OBJS_m0)) $(TNODE_MAIN_OBJS)
$(TNODE_ALL_OBJS): $(TNODE_HDRS)
$(TNODE_ALL_OBJS): TARGET_DEFS = $(TNODE_INC)
$(filter $(TGT)/m0/%,$(TNODE_ALL_OBJS)): TARGET_DEFS = $(TNODE_INC) $(TNODE_M0_DEFS)
$(TGT)/m4f/target_node.elf: $(TGT)/m4f/obj/host_tests/target/target_node.o $(TNODE_OBJS_m4f)
$(TGT)/m0/target_node.elf: $(TGT)/m0/obj/host_tests/target/target_node.o $(TNODE_OBJS_m0)
$(TGT)/m4f/bench_node.elf: $(TGT)/m4f/obj/host_tests/target/bench_node.o $(TNODE_OBJS_m4f)
$(TGT)/m0/bench_node.elf: $(TGT)/m0/obj/host_tests/target/bench_node.o $(TNODE_OBJS_m0)
.SECONDARY: $(TNODE_OBJS_m4f) $(TNODE_OBJS_m0) $(TNODE_MAIN_OBJS)

TARGET_TEST_ELFS := $(TGT)/m4f/target_cardan.elf $(TGT)/m0/target_cardan.elf
TARGET_NODE_ELFS := $(TGT)/m4f/target_node.elf $(TGT)/m0/target_node.elf
TARGET_PROBE_ELFS := $(TGT)/m4f/target_exit_probe.elf $(TGT)/m0/target_exit_probe.elf \
	$(TGT)/m4f/target_count_probe.elf $(TGT)/m0/target_count_probe.elf

# Host side: the same program on the host (the reference) and the comparison tool.
TARGET_HOST_BIN := $(TGT)/host/target_cardan
TARGET_COMPARE := $(TGT)/host/target_compare
$(TARGET_HOST_BIN): host_tests/target/target_cardan.c host_tests/target/host_target_io.c \
		firmware/target/target_print.c $(TARGET_BOARD_HDRS) $(TARGET_CHECK_HDRS) $(CARDAN_HDRS) \
		$(LIBCARDAN)
	@mkdir -p $(dir $@)
	$(CC) $(LIB_CFLAGS) -Icardan -Ifirmware/target $(filter %.c,$^) $(LIBCARDAN) -lm \
	  $(LDFLAGS_SAN) -o $@
TARGET_NODE_HOST_BIN := $(TGT)/host/target_node
TARGET_NODE_COMPARE := $(TGT)/host/target_node_compare
$(TARGET_NODE_HOST_BIN): host_tests/target/target_node.c host_tests/target/target_node_fx.c \
		host_tests/target/host_target_io.c firmware/target/target_print.c $(TARGET_BOARD_HDRS) \
		$(TARGET_CHECK_HDRS) $(TNODE_HDRS) $(NODE_LIBS) $(LIBBNO055_MODEL) $(LIBHAL_MOCK)
	@mkdir -p $(dir $@)
	$(CC) $(LIB_CFLAGS) -Icardan -Ifirmware/target $(TNODE_INC) $(HAL_CFLAGS) $(filter %.c,$^) \
	  $(NODE_LIBS) $(LIBBNO055_MODEL) $(LIBHAL_MOCK) -lm $(LDFLAGS_SAN) -o $@
TARGET_NODE_HOST_FIXED_BIN := $(TGT)/host/target_node_fixed
$(TARGET_NODE_HOST_FIXED_BIN): host_tests/target/target_node.c host_tests/target/target_node_fx.c \
		host_tests/target/host_target_io.c firmware/target/target_print.c $(TARGET_BOARD_HDRS) \
		$(TARGET_CHECK_HDRS) $(TNODE_HDRS) $(NODE_FIXED_LIBS) $(LIBBNO055_MODEL) $(LIBHAL_MOCK)
	@mkdir -p $(dir $@)
	$(CC) $(LIB_CFLAGS) -DNODE_FIXED_ONLY -Icardan -Ifirmware/target $(TNODE_INC) $(HAL_CFLAGS) \
	  $(filter %.c,$^) $(NODE_FIXED_LIBS) $(LIBBNO055_MODEL) $(LIBHAL_MOCK) -lm $(LDFLAGS_SAN) -o $@
$(TARGET_NODE_COMPARE): host_tests/target/target_node_compare.c host_tests/target/compare_result.h
	@mkdir -p $(dir $@)
	$(CC) $(HOST_CFLAGS) $< $(LDFLAGS_SAN) -o $@
$(TARGET_COMPARE): host_tests/target/target_compare.c host_tests/target/compare_result.h
	@mkdir -p $(dir $@)
	$(CC) $(HOST_CFLAGS) $< -lm $(LDFLAGS_SAN) -o $@

# The TCG plugin, a host shared object (no sanitizers: QEMU loads it).
TARGET_PLUGIN := $(TGT)/insn_count.so
$(TARGET_PLUGIN): tools/qemu/insn_count.c tools/qemu/qemu_plugin_api.h
	@mkdir -p $(dir $@)
	$(CC) $(filter-out $(SANFLAGS),$(HOST_CFLAGS)) -fPIC -shared -fvisibility=hidden $< -o $@

# Without the cross compiler (not root, package missing) the run prints SKIP.
TARGET_HAVE_CC := $(shell command -v $(TARGET_CC) 2>/dev/null)
TARGET_SKIP := $(if $(TARGET_HAVE_CC),,$(TARGET_CC) not installed (package gcc-arm-none-eabi))

target-images: $(TARGET_TEST_ELFS) $(TARGET_NODE_ELFS) $(TARGET_PROBE_ELFS)

# Run alone (RESULTS not given by `make test`): fresh results file and summary.
ifeq ($(origin RESULTS),command line)
TARGET_STANDALONE :=
else
TARGET_STANDALONE := 1
endif

test-target: $(TARGET_HOST_BIN) $(TARGET_COMPARE) $(TARGET_NODE_HOST_BIN) $(TARGET_NODE_COMPARE) \
		$(TARGET_NODE_HOST_FIXED_BIN) \
		$(TARGET_PLUGIN) $(if $(TARGET_HAVE_CC),target-images)
ifneq ($(TARGET_STANDALONE),)
	@mkdir -p $(dir $(RESULTS))
	@rm -f $(RESULTS)
endif
	@TARGET_SKIP='$(TARGET_SKIP)' TARGET_HOST_BIN=$(TARGET_HOST_BIN) \
	  TARGET_COMPARE=$(TARGET_COMPARE) TARGET_OUT=$(TGT)/run TARGET_SIZE=$(TARGET_SIZE) \
	  TARGET_IMAGES='$(foreach c,m4f m0,$(c):$(TARGET_MACHINE_$(c)):$(TGT)/$(c)/target_cardan.elf)' \
	  TARGET_PROBES='$(foreach c,m4f m0,$(c):$(TARGET_MACHINE_$(c)):$(TGT)/$(c)/target_exit_probe.elf)' \
	  TARGET_COUNT='$(foreach c,m4f m0,$(c):$(TARGET_MACHINE_$(c)):$(TGT)/$(c)/target_count_probe.elf)' \
	  TARGET_PLUGIN=$(TARGET_PLUGIN) TARGET_NM=$(TARGET_NM) \
	  TARGET_STACK='m4f:$(TGT)/m4f/obj/cardan/cardan_float.ci,$(TGT)/m4f/obj/cardan/cardan_fixed.ci m0:$(TGT)/m0/obj/cardan/cardan_fixed.ci' \
	  TARGET_NODE_HOST_BIN=$(TARGET_NODE_HOST_BIN) TARGET_NODE_COMPARE=$(TARGET_NODE_COMPARE) \
	  TARGET_NODE_HOST_FIXED_BIN=$(TARGET_NODE_HOST_FIXED_BIN) \
	  TARGET_NODE_IMAGES='$(foreach c,m4f m0,$(c):$(TARGET_MACHINE_$(c)):$(TGT)/$(c)/target_node.elf:$(if $(filter m0,$(c)),fixed,full))' \
	  TARGET_NODE_STACK='$(foreach c,m4f m0,$(c):$(subst $(TNODE_SPACE),$(TNODE_COMMA),$(TNODE_OBJS_$(c):.o=.ci)))' \
	  QEMU_ARM=$(QEMU_ARM) host_tests/run-tests.sh $(RESULTS) target host_tests/target/test_target.sh
ifneq ($(TARGET_STANDALONE),)
	@host_tests/summary.sh $(RESULTS)
endif

# make bench-target: the bench images.
$(TGT)/m4f/bench_cardan.elf: $(TGT)/m4f/obj/host_tests/target/bench_cardan.o \
	$(TGT)/m4f/obj/host_tests/target/bench_floor.o $(TARGET_FLOAT_SRCS:%.c=$(TGT)/m4f/obj/%.o)
# the floor kernel may fuse multiply-adds (the library may not: FPFLAGS)
$(TGT)/m4f/obj/host_tests/target/bench_floor.o: TARGET_DEFS := -ffp-contract=fast
$(TGT)/m4f/obj/host_tests/target/bench_floor.o $(TGT)/m4f/obj/host_tests/target/bench_cardan.o: \
	host_tests/target/bench_floor.h
$(TGT)/m0/bench_cardan.elf: $(TGT)/m0/obj/host_tests/target/bench_cardan.o \
	$(TARGET_FIXED_SRCS:%.c=$(TGT)/m0/obj/%.o)

bench-target: $(TARGET_PLUGIN) $(TGT)/m4f/bench_cardan.elf $(TGT)/m0/bench_cardan.elf \
		$(TGT)/m4f/bench_node.elf $(TGT)/m0/bench_node.elf
	@tools/qemu/bench-target.sh $(TARGET_PLUGIN) $(TARGET_NM) $(TGT)/bench \
	  $(foreach c,m4f m0,$(c):$(TARGET_MACHINE_$(c)):$(TGT)/$(c)/bench_cardan.elf)
	@tools/qemu/bench-target.sh $(TARGET_PLUGIN) $(TARGET_NM) $(TGT)/bench-node \
	  $(foreach c,m4f m0,$(c):$(TARGET_MACHINE_$(c)):$(TGT)/$(c)/bench_node.elf)
