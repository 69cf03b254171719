# firmware/: the BNO055 driver and its register model (issue 5).
#
# libbno055.a: the driver (C99, over the HAL interfaces only).
# libbno055_model.a: the register-level model for the mock I2C bus (C99, no heap); programs
# using it also link $(LIBHAL_MOCK).
BNO055_HDRS := firmware/bno055.h firmware/bno055_regs.h
BNO055_MODEL_HDRS := firmware/bno055_model.h firmware/bno055_regs.h
BNO055_OBJ := $(BUILD)/obj/firmware/bno055.o
BNO055_MODEL_OBJ := $(BUILD)/obj/firmware/bno055_model.o
LIBBNO055 := $(BUILD)/libbno055.a
LIBBNO055_MODEL := $(BUILD)/libbno055_model.a

all: $(LIBBNO055) $(LIBBNO055_MODEL)

$(BNO055_OBJ): firmware/bno055.c $(BNO055_HDRS) $(HAL_HDRS)
	@mkdir -p $(dir $@)
	$(CC) $(LIB_CFLAGS) $(HAL_CFLAGS) -Ifirmware -c $< -o $@

$(BNO055_MODEL_OBJ): firmware/bno055_model.c $(BNO055_MODEL_HDRS) $(HAL_HDRS) $(HAL_MOCK_HDRS)
	@mkdir -p $(dir $@)
	$(CC) $(LIB_CFLAGS) $(HAL_CFLAGS) -Ifirmware -c $< -o $@

$(LIBBNO055): $(BNO055_OBJ)
	@mkdir -p $(dir $@)
	rm -f $@
	$(AR) rcs $@ $^

$(LIBBNO055_MODEL): $(BNO055_MODEL_OBJ)
	@mkdir -p $(dir $@)
	rm -f $@
	$(AR) rcs $@ $^

# Driver against the model on the mock HAL; angles checked through libcardan.
TEST_BINS += $(BUILD)/tests/test_bno055

$(BUILD)/tests/test_bno055: host_tests/test_bno055.c host_tests/testlib.h $(BNO055_HDRS) \
  $(BNO055_MODEL_HDRS) $(LIBBNO055) $(LIBBNO055_MODEL) $(LIBHAL_MOCK) $(LIBCARDAN)
	@mkdir -p $(dir $@)
	$(CC) $(HOST_CFLAGS) $(HAL_CFLAGS) -Ifirmware -Icardan -Ifirmware/mcu -Ihal/mcu $< $(LIBBNO055) $(LIBBNO055_MODEL) \
	  $(LIBHAL_MOCK) $(LIBCARDAN) -lm $(LDFLAGS_SAN) -o $@
