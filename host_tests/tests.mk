# host_tests/: unit and integration tests.  Each test_*.c is one program.
TEST_DEPS +=
TEST_BINS += $(BUILD)/tests/test_cardan
TEST_SCRIPTS +=
TEST_EXTRA +=

$(BUILD)/tests/test_cardan: host_tests/test_cardan.c host_tests/testlib.h host_tests/reference.h \
		host_tests/many_check.h $(LIBCARDAN)
	@mkdir -p $(dir $@)
	$(CC) $(HOST_CFLAGS) $(if $(CARDAN_X86_64),-DCARDAN_TEST_AVX2) -Icardan $< $(LIBCARDAN) -lm \
	  $(LDFLAGS_SAN) -o $@

# make install into a scratch DESTDIR and a user's program through pkg-config
# (host build only: the sanitizer build is not for installing).
TEST_DEPS += pkg-config
TEST_EXTRA += test-install
.PHONY: test-install
test-install: all
	@BUILD=$(BUILD) host_tests/run-tests.sh $(RESULTS) install host_tests/test_install.sh

# The same sources built with Clang, and the vector lanes' bit-identity tests
# run from that build.
TEST_DEPS += clang
TEST_EXTRA += test-clang
.PHONY: test-clang
test-clang:
	@BUILD=$(BUILD) host_tests/run-tests.sh $(RESULTS) clang host_tests/test_clang.sh

# clang-format, cppcheck and clang-tidy over the project's own sources.
TEST_DEPS += clang-format cppcheck clang-tidy
TEST_EXTRA += test-style
.PHONY: test-style
test-style:
	@host_tests/run-tests.sh $(RESULTS) style host_tests/test_style.sh

# The same library tests against the one-lane scalar kernel that targets
# without SIMD (Cortex-M) compile (CARDAN_NO_SIMD forces it on the host).
TEST_BINS += $(BUILD)/tests/test_cardan_scalar
$(BUILD)/tests/test_cardan_scalar: host_tests/test_cardan.c host_tests/testlib.h host_tests/reference.h \
		host_tests/many_check.h $(CARDAN_SRCS) cardan/cardan_impl.inc $(CARDAN_HDRS) cardan/cardan_internal.h
	@mkdir -p $(dir $@)
	$(CC) $(HOST_CFLAGS) -DCARDAN_NO_SIMD -Icardan $< $(CARDAN_SRCS) -lm $(LDFLAGS_SAN) -o $@
