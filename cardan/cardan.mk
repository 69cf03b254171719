# cardan/: the angle library (libcardan.a).
CARDAN_SRCS := cardan/cardan_seq.c cardan/cardan_double.c cardan/cardan_float.c
# x86-64 (GCC or Clang): a second double object with AVX2 (four lanes per
# vector), chosen at run time by cardan_angles_from_matrix on CPUs that have it.
CARDAN_X86_64 := $(findstring x86_64,$(shell $(CC) -dumpmachine 2>/dev/null))
ifneq ($(CARDAN_X86_64),)
# The float object likewise for cardan_angles_from_matrices_f alone (eight lanes).
CARDAN_SRCS += cardan/cardan_double_avx2.c cardan/cardan_float_avx2.c
$(BUILD)/obj/cardan/cardan_double_avx2.o: CARDAN_OBJ_FLAGS := -mavx2
$(BUILD)/obj/cardan/cardan_double.o: CARDAN_OBJ_FLAGS := -DCARDAN_AVX2_DISPATCH
$(BUILD)/obj/cardan/cardan_float_avx2.o: CARDAN_OBJ_FLAGS := -mavx2
$(BUILD)/obj/cardan/cardan_float.o: CARDAN_OBJ_FLAGS := -DCARDAN_AVX2_MATRICES
endif
CARDAN_HDRS := cardan/cardan.h
CARDAN_OBJS := $(CARDAN_SRCS:%.c=$(BUILD)/obj/%.o)
LIBCARDAN := $(BUILD)/libcardan.a

all: $(LIBCARDAN)


$(BUILD)/obj/cardan/%.o: cardan/%.c cardan/*.h cardan/cardan_impl.inc
	@mkdir -p $(dir $@)
	$(CC) $(LIB_CFLAGS) $(CARDAN_OBJ_FLAGS) -Icardan -c $< -o $@

$(LIBCARDAN): $(CARDAN_OBJS)
	@mkdir -p $(dir $@)
	rm -f $@
	$(AR) rcs $@ $^
