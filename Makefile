# phasegest — build, tests, benchmarks.
#
#   make            build the library and every executable into build/
#   make test       run the test suite (closing line "N passed, N failed")
#   make asan       the same tests built with AddressSanitizer + UBSan
#   make bench      benchmarks (figures printed, never asserted)
#   make deps       install the Debian packages the build needs (as root)
#   make demo       the main job end to end on the built-in dataset
#
# Every .c in extract/ dataset/ train/ generate/ evaluate/ is one executable,
# build/bin/pg-<name>; every tests/test_*.c is one test program.

CC      ?= cc
BUILD   ?= build
SAN     ?=
PKGS     = sndfile fftw3f sqlite3 openblas

OPT     ?= -O2
CFLAGS  ?= $(OPT) -g
WARN     = -std=c11 -Wall -Wextra -Werror -Wshadow -Wvla -Wformat=2
DEFS     = -D_DEFAULT_SOURCE -D_POSIX_C_SOURCE=200809L
ifneq ($(SAN),)
CFLAGS  += -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined
LDSAN    = -fsanitize=address,undefined
endif
# Deferred (=, not :=): on a fresh machine the packages are installed by the
# deps stamp below before the first compile asks pkg-config.
PKG_CFLAGS = $(shell pkg-config --cflags $(PKGS) 2>/dev/null)
PKG_LIBS   = $(shell pkg-config --libs $(PKGS) 2>/dev/null)
DEPS_STAMP := $(BUILD)/.deps-ok
ALL_CFLAGS = $(WARN) $(DEFS) $(CFLAGS) -Ilib -Itests/support -I$(BUILD)/gen $(PKG_CFLAGS) -MMD -MP
LDLIBS     = $(PKG_LIBS) -lcsv -lm -lpthread

LIB_SRC   := $(sort $(shell find lib -name "*.c"))
GEN_SRC   := pg_schemas pg_genea_skeleton pg_build_info
LIB_OBJ   := $(patsubst lib/%.c,$(BUILD)/obj/lib/%.o,$(LIB_SRC)) $(GEN_SRC:%=$(BUILD)/obj/gen/%.o)
LIB_A     := $(BUILD)/libphasegest.a
PROG_SRC  := $(wildcard extract/*.c dataset/*.c train/*.c generate/*.c evaluate/*.c)
PROGS     := $(foreach s,$(PROG_SRC),$(BUILD)/bin/pg-$(basename $(notdir $(s))))
TEST_SRC  := $(wildcard tests/test_*.c)
TESTS     := $(patsubst tests/%.c,$(BUILD)/tests/%,$(TEST_SRC))
TEST_LIB  := $(wildcard tests/support/*.c)
BENCH_SRC := $(wildcard bench/*.c)
BENCHES   := $(patsubst bench/%.c,$(BUILD)/bench/%,$(BENCH_SRC))
SCHEMAS   := $(sort $(wildcard schemas/[0-9]*.sql))

.SECONDARY:
.PHONY: all test asan bench bench-run deps setup demo clean FORCE
all: $(LIB_A) $(PROGS)

deps setup:
	sh scripts/install-deps.sh

# A fresh machine gets its packages on the first build.
$(DEPS_STAMP): scripts/install-deps.sh
	@mkdir -p $(@D)
	@sh scripts/install-deps.sh >/dev/null
	@touch $@

$(BUILD)/gen/pg_schemas.c: $(SCHEMAS) scripts/embed-sql.sh
	@mkdir -p $(@D)
	sh scripts/embed-sql.sh $@ $(SCHEMAS)

# What this build is (--version, provenance in the store): git describe, the
# compiler, the CFLAGS. Looked at on every make (FORCE) but rewritten only
# when it changed, so a no-op make relinks nothing.
$(BUILD)/gen/pg_build_info.c: FORCE
	@mkdir -p $(@D)
	@sh scripts/embed-version.sh $@ "$(CC)" "$(CFLAGS)"
FORCE:

# The GENEA skeleton is data (a BVH file), compiled in so that pg-gendata
# works from an installed binary.
$(BUILD)/gen/pg_genea_skeleton.c: lib/motion/genea2023_skeleton.bvh scripts/embed-skeleton.sh
	@mkdir -p $(@D)
	sh scripts/embed-skeleton.sh $@ lib/motion/genea2023_skeleton.bvh

$(BUILD)/obj/gen/%.o: $(BUILD)/gen/%.c | $(DEPS_STAMP)
	@mkdir -p $(@D)
	$(CC) $(ALL_CFLAGS) -c $< -o $@

$(BUILD)/obj/%.o: %.c | $(DEPS_STAMP)
	@mkdir -p $(@D)
	$(CC) $(ALL_CFLAGS) -c $< -o $@

$(LIB_A): $(LIB_OBJ)
	@rm -f $@
	ar rcs $@ $^

define prog_rule
$(BUILD)/bin/pg-$(basename $(notdir $(1))): $(BUILD)/obj/$(basename $(1)).o $(LIB_A)
	@mkdir -p $$(@D)
	$$(CC) $$(LDSAN) -o $$@ $$^ $$(LDLIBS)
endef
$(foreach s,$(PROG_SRC),$(eval $(call prog_rule,$(s))))

TEST_LIB_OBJ := $(patsubst %.c,$(BUILD)/obj/%.o,$(TEST_LIB))
$(BUILD)/tests/%: $(BUILD)/obj/tests/%.o $(TEST_LIB_OBJ) $(LIB_A)
	@mkdir -p $(@D)
	$(CC) $(LDSAN) -o $@ $^ $(LDLIBS)

$(BUILD)/bench/%: $(BUILD)/obj/bench/%.o $(TEST_LIB_OBJ) $(LIB_A)
	@mkdir -p $(@D)
	$(CC) $(LDSAN) -o $@ $^ $(LDLIBS)

test: all $(TESTS)
	@sh tests/run.sh $(BUILD)

asan:
	$(MAKE) BUILD=build-asan SAN=1 OPT=-O1 test

# Benchmarks get their own optimised build folder (flags are not tracked per
# object, so sharing build/ would silently benchmark -O2 objects).
bench:
	$(MAKE) BUILD=build-bench OPT="-O3 -march=native" bench-run

bench-run: all $(BENCHES)
	@sh bench/run.sh $(BUILD)

# The README's results block is the demo's own output (scripts/readme-results.sh).
demo: all
	$(MAKE) -f pipeline.mk
	@sh scripts/readme-results.sh out/metrics.txt out/store.db $(BUILD)/bin/pg-store README.md

# Fuzzing: every reader of outside data under libFuzzer (clang, ASan + UBSan)
# for FUZZ_SECONDS each, two at a time with -j2 (tests/fuzz/fuzz.mk; results
# in build-fuzz/results.txt, figures in docs/reliability.md).
.PHONY: fuzz
FUZZ_SECONDS ?= 60
fuzz:
	$(MAKE) -f tests/fuzz/fuzz.mk FUZZ_SECONDS=$(FUZZ_SECONDS)

clean:
	rm -rf build build-asan build-bench

-include $(shell find $(BUILD)/obj -name '*.d' 2>/dev/null)
