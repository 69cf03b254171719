# cardan/: the fixed-point angle extractor (issue 3).
#
# cardan_fixed.c is integer only (it also builds for Cortex-M0, see below);
# cardan_fixed_host.c holds the host conversions that use double.  Both join
# libcardan.a (the archive rule of cardan.mk was read before this fragment,
# so the objects are added as extra prerequisites of the archive, where its
# $^ picks them up).
FIXED_SRCS := cardan/cardan_fixed.c cardan/cardan_fixed_host.c
FIXED_HDRS := cardan/cardan_fixed.h cardan/cardan_fixed_host.h
# x86-64: 24 AVX2 lanes (three registers) for cardan_angles_from_matrices_q30, chosen at run
# time (CARDAN_X86_64 from cardan.mk).
ifneq ($(CARDAN_X86_64),)
FIXED_SRCS += cardan/cardan_fixed_avx2.c
$(BUILD)/obj/cardan/cardan_fixed_avx2.o: CARDAN_OBJ_FLAGS := -mavx2
$(BUILD)/obj/cardan/cardan_fixed.o: CARDAN_OBJ_FLAGS := -DCARDAN_FIXED_AVX2
endif
FIXED_OBJS := $(FIXED_SRCS:%.c=$(BUILD)/obj/%.o)
CARDAN_OBJS += $(FIXED_OBJS)
CARDAN_HDRS += $(FIXED_HDRS)
$(LIBCARDAN): $(FIXED_OBJS)

TEST_BINS += $(BUILD)/tests/test_fixed

$(BUILD)/tests/test_fixed: host_tests/test_fixed.c host_tests/testlib.h host_tests/reference.h \
		host_tests/many_check.h $(FIXED_HDRS) cardan/cardan_fixed_internal.h $(LIBCARDAN)
	@mkdir -p $(dir $@)
	$(CC) $(HOST_CFLAGS) $(if $(CARDAN_X86_64),-DCARDAN_TEST_AVX2) -Icardan $< $(LIBCARDAN) -lm \
	  $(LDFLAGS_SAN) -o $@

# Cortex-M0 check: the integer sources (and the sequence table they use)
# built with arm-none-eabi-gcc for a core without FPU must not reference any
# floating-point helper or libm function, and no table may exceed 1 KiB.
# The script also proves that its check fails on a probe with a float
# operation, and prints the code size.
TEST_DEPS += gcc-arm-none-eabi binutils-arm-none-eabi libnewlib-arm-none-eabi
TEST_EXTRA += test-fixed-m0
FIXED_M0_SRCS := cardan/cardan_fixed.c cardan/cardan_seq.c
FIXED_M0_CC ?= arm-none-eabi-gcc
FIXED_M0_CFLAGS := -std=c99 $(WARN) -mcpu=cortex-m0 -mthumb -mfloat-abi=soft -O2 -ffreestanding

.PHONY: test-fixed-m0
test-fixed-m0:
	@mkdir -p $(BUILD)/m0
	@M0_CC='$(FIXED_M0_CC)' M0_CFLAGS='$(FIXED_M0_CFLAGS) -Icardan' M0_SRCS='$(FIXED_M0_SRCS)' \
	  M0_OUT='$(BUILD)/m0' host_tests/run-tests.sh $(RESULTS) m0 host_tests/check_m0_nofloat.sh
