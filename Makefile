# cardan-node: top-level build.  `make` builds the library and the CLI,
# `make test` installs what the tests need (Debian packages, only when
# missing) and runs every test, also under ASan+UBSan; `make bench` runs the
# benchmarks; `make install` honours PREFIX and DESTDIR.
#
# Each part of the tree adds its own rules in a fragment (*.mk) included
# below; they share the variables defined here.

CC ?= cc
AR ?= ar
BUILD ?= build
PREFIX ?= /usr/local
DESTDIR ?=

WARN := -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Werror
OPT ?= -O2 -g
# -ffp-contract=off: no silent FMA contraction, so results do not depend on
# the target's instruction set; -fno-math-errno: sqrt is an instruction.
FPFLAGS := -ffp-contract=off -fno-math-errno
SAN ?=
ifeq ($(SAN),1)
SANFLAGS := -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer
else
SANFLAGS :=
endif

# C99 freestanding-compatible subset for cardan/, hal/ interfaces, firmware/;
# C11 for host code (tests, tools).
LIB_CFLAGS := -std=c99 $(WARN) $(OPT) $(FPFLAGS) $(SANFLAGS)
HOST_CFLAGS := -std=c11 -D_DEFAULT_SOURCE $(WARN) $(OPT) $(FPFLAGS) $(SANFLAGS)
LDFLAGS_SAN := $(SANFLAGS)

RESULTS = $(BUILD)/test-results.txt

.PHONY: all test test-unit test-asan bench install clean format format-check lint tidy run demo deps
all:

include cardan/cardan.mk
include cardan/fixed.mk
include hal/hal.mk
include hal/mcu/mcu_can.mk
include hal/mcu/mcu.mk
include firmware/firmware.mk
include firmware/bno055.mk
include firmware/imu.mk
include firmware/node.mk
include tools/tools.mk
include tools/cli.mk
include tools/sim.mk
include tools/uml/uml.mk
include tools/qemu/qemu.mk
include host_tests/tests.mk

# Host packages the tests need, installed only when missing (Debian).
deps:
	@tools/ensure-deps.sh $(TEST_DEPS)

# make test: every suite; the closing line sums them all.  The test programs
# are built JOBS at a time (default: the CPUs); the suites run one by one.
JOBS ?= $(shell nproc 2>/dev/null || echo 1)
test: deps
	@mkdir -p $(BUILD)
	@rm -f $(RESULTS)
	@$(MAKE) --no-print-directory -j$(JOBS) test-bins
	@$(MAKE) --no-print-directory test-unit RESULTS=$(abspath $(RESULTS))
	@$(MAKE) --no-print-directory -j$(JOBS) BUILD=$(BUILD)/asan SAN=1 test-bins
	@$(MAKE) --no-print-directory BUILD=$(BUILD)/asan SAN=1 test-unit RESULTS=$(abspath $(RESULTS)) LABEL=asan
	@$(MAKE) --no-print-directory test-extra RESULTS=$(abspath $(RESULTS))
	@host_tests/summary.sh $(RESULTS)

LABEL ?= host
# the test programs alone (built in parallel by make test)
.PHONY: test-bins
test-bins: $(TEST_BINS)
test-unit: $(TEST_BINS)
	@host_tests/run-tests.sh $(RESULTS) $(LABEL) $(TEST_BINS) $(TEST_SCRIPTS)

test-asan:
	@mkdir -p $(BUILD)/asan
	@rm -f $(BUILD)/asan/test-results.txt
	@$(MAKE) --no-print-directory BUILD=$(BUILD)/asan SAN=1 test-unit RESULTS=$(abspath $(BUILD)/asan/test-results.txt) LABEL=asan
	@host_tests/summary.sh $(BUILD)/asan/test-results.txt

test-extra: $(TEST_EXTRA)

clean:
	rm -rf $(BUILD)

# The project's own C sources (not build outputs), for format and lint.
# Outside a git checkout (a release tarball) the same tree by find.
OWN_SRCS = $(or $(shell git ls-files '*.c' '*.h' '*.inc' 2>/dev/null),\
  $(shell find cardan hal firmware tools host_tests \( -name '*.c' -o -name '*.h' -o -name '*.inc' \) -print 2>/dev/null | sort))
format:
	clang-format -i $(filter-out %.inc,$(OWN_SRCS))
format-check:
	clang-format --dry-run -Werror $(filter-out %.inc,$(OWN_SRCS))
# cppcheck one file at a time: cardan_double.c and cardan_float.c instantiate
# the same static functions, which whole-program analysis would mix up.
lint:
	@for f in $(filter %.c,$(OWN_SRCS)); do \
	  cppcheck --quiet --error-exitcode=1 --enable=warning,performance,portability \
	    --std=c11 --inline-suppr -D_DEFAULT_SOURCE -DGPIOD_LINE_BULK_MAX_LINES=64 -Icardan -Ihal/include -Ifirmware -Itools $$f || exit 1; \
	done
# clang-tidy with .clang-tidy (host_tests/.clang-tidy for the tests), each
# file with the flags it is built with where they matter (tools/tidy.sh).  The
# libgpiod v1 backend only where the build uses it (libgpiod 1.x installed);
# else a SKIP line says so.
TIDY_GPIO_SKIP := $(if $(filter %gpio_none.c,$(HAL_LINUX_GPIO_SRC)),hal/linux/hal_linux_gpio_v1.c)
tidy:
	@$(if $(TIDY_GPIO_SKIP),echo "SKIP tidy $(TIDY_GPIO_SKIP): libgpiod 1.x not installed (package libgpiod-dev)";)
	@tools/tidy.sh $(filter-out $(TIDY_GPIO_SKIP),$(filter %.c,$(OWN_SRCS)))

# make install: library, headers, CLI, the cardan-node daemon and a pkg-config file
# (PREFIX, DESTDIR).
INCDIR = $(PREFIX)/include/cardan
LIBDIR = $(PREFIX)/lib
BINDIR = $(PREFIX)/bin
PCDIR = $(LIBDIR)/pkgconfig
VERSION := 0.1.0
INSTALL_HDRS = cardan/cardan.h $(filter-out cardan/cardan_internal.h,$(FIXED_HDRS))
install: all
	install -d $(DESTDIR)$(INCDIR) $(DESTDIR)$(LIBDIR) $(DESTDIR)$(BINDIR) $(DESTDIR)$(PCDIR)
	install -m 644 $(INSTALL_HDRS) $(DESTDIR)$(INCDIR)/
	install -m 644 $(LIBCARDAN) $(DESTDIR)$(LIBDIR)/
	install -m 755 $(CLI_BIN) $(NODE_BIN) $(DESTDIR)$(BINDIR)/
	sed -e 's|@PREFIX@|$(PREFIX)|' -e 's|@VERSION@|$(VERSION)|' cardan/cardan.pc.in \
	  > $(DESTDIR)$(PCDIR)/cardan.pc
