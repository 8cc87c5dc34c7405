# tests/fuzz/fuzz.mk — libFuzzer targets for every reader of outside data.
#
#   make -f tests/fuzz/fuzz.mk                     build, then run each target FUZZ_SECONDS (60)
#   make -f tests/fuzz/fuzz.mk FUZZ_SECONDS=30 -j2 two targets at a time
#   make -f tests/fuzz/fuzz.mk build               only build $(FUZZ_BUILD)/fuzz_<reader>
#   make -f tests/fuzz/fuzz.mk run-bvh             one target
#   make -f tests/fuzz/fuzz.mk FUZZ_TARGETS="bvh tsv"
#
# Everything (the library included) is compiled by clang with libFuzzer's
# coverage instrumentation plus AddressSanitizer and UBSan (UB aborts).
# Each run starts from the committed seeds (tests/fuzz/corpus/<reader>/) and a
# working corpus ($(FUZZ_BUILD)/corpus/<reader>/, kept between runs, never
# committed). A crash, leak, UB, timeout (> 10 s) or allocation above
# FUZZ_MALLOC_MB saves the input under $(FUZZ_BUILD)/artifacts/ and fails the
# run. The closing summary ($(FUZZ_BUILD)/results.txt) gives the executions
# of each target; docs/reliability.md records them.

FUZZ_BUILD   ?= build-fuzz
FUZZ_SECONDS ?= 60
FUZZ_MALLOC_MB ?= 1024
FUZZ_TARGETS ?= bvh tsv vocab metadata audio npy joints store
FUZZ_CC      ?= clang
PKGS          = sndfile fftw3f sqlite3 openblas

SAN      = -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer
CFLAGS_F = -std=c11 -g -O1 -Wall -Wextra -Wno-unused-parameter -D_DEFAULT_SOURCE \
           -D_POSIX_C_SOURCE=200809L -Ilib -I$(FUZZ_BUILD)/gen \
           $(shell pkg-config --cflags $(PKGS) 2>/dev/null) $(SAN)
LIBS_F   = $(shell pkg-config --libs $(PKGS) 2>/dev/null) -lcsv -lm -lpthread

LIB_SRC  := $(sort $(shell find lib -name "*.c"))
LIB_OBJ  := $(patsubst lib/%.c,$(FUZZ_BUILD)/obj/%.o,$(LIB_SRC)) $(FUZZ_BUILD)/obj/pg_schemas.o \
            $(FUZZ_BUILD)/obj/pg_genea_skeleton.o $(FUZZ_BUILD)/obj/pg_build_info.o
FUZZERS  := $(foreach t,$(FUZZ_TARGETS),$(FUZZ_BUILD)/fuzz_$(t))
SCHEMAS  := $(sort $(wildcard schemas/[0-9]*.sql))

# Longest input per target: text readers get room for long lines, the store
# a few pages more than its seed.
MAXLEN_bvh = 65536
MAXLEN_tsv = 16384
MAXLEN_vocab = 16384
MAXLEN_metadata = 8192
MAXLEN_audio = 32768
MAXLEN_npy = 8192
MAXLEN_joints = 4096
MAXLEN_store = 262144

.PHONY: all build run clean-fuzz FORCE $(addprefix run-,$(FUZZ_TARGETS))
.SECONDARY:

all: run

build: $(FUZZERS)

$(FUZZ_BUILD)/gen/pg_schemas.c: $(SCHEMAS) scripts/embed-sql.sh
	@mkdir -p $(@D)
	sh scripts/embed-sql.sh $@ $(SCHEMAS)

$(FUZZ_BUILD)/gen/pg_genea_skeleton.c: lib/motion/genea2023_skeleton.bvh scripts/embed-skeleton.sh
	@mkdir -p $(@D)
	sh scripts/embed-skeleton.sh $@ lib/motion/genea2023_skeleton.bvh

# What lib/cli/pg_version.c reports (rewritten only when it changed).
$(FUZZ_BUILD)/gen/pg_build_info.c: FORCE
	@mkdir -p $(@D)
	@sh scripts/embed-version.sh $@ "$(FUZZ_CC)" "$(CFLAGS_F)"
FORCE:

$(FUZZ_BUILD)/obj/pg_build_info.o: $(FUZZ_BUILD)/gen/pg_build_info.c
	@mkdir -p $(@D)
	$(FUZZ_CC) $(CFLAGS_F) -fsanitize=fuzzer-no-link -c $< -o $@

$(FUZZ_BUILD)/obj/pg_genea_skeleton.o: $(FUZZ_BUILD)/gen/pg_genea_skeleton.c
	@mkdir -p $(@D)
	$(FUZZ_CC) $(CFLAGS_F) -fsanitize=fuzzer-no-link -c $< -o $@

$(FUZZ_BUILD)/obj/pg_schemas.o: $(FUZZ_BUILD)/gen/pg_schemas.c
	@mkdir -p $(@D)
	$(FUZZ_CC) $(CFLAGS_F) -fsanitize=fuzzer-no-link -c $< -o $@

$(FUZZ_BUILD)/obj/%.o: lib/%.c
	@mkdir -p $(@D)
	$(FUZZ_CC) $(CFLAGS_F) -fsanitize=fuzzer-no-link -MMD -MP -c $< -o $@

$(FUZZ_BUILD)/libphasegest-fuzz.a: $(LIB_OBJ)
	@rm -f $@
	ar rcs $@ $^

$(FUZZ_BUILD)/fuzz_%: tests/fuzz/fuzz_%.c tests/fuzz/fuzz_target.h $(FUZZ_BUILD)/libphasegest-fuzz.a
	$(FUZZ_CC) $(CFLAGS_F) -Itests/fuzz -fsanitize=fuzzer -o $@ $< \
	    $(FUZZ_BUILD)/libphasegest-fuzz.a $(LIBS_F)

# One run: seeds + working corpus, options from tests/fuzz/<reader>.dict when
# present. The summary line is "reader: N executions in S s, <verdict>".
define run_rule
run-$(1): $(FUZZ_BUILD)/fuzz_$(1)
	@mkdir -p $(FUZZ_BUILD)/corpus/$(1) $(FUZZ_BUILD)/artifacts $(FUZZ_BUILD)/logs
	@echo "fuzz: $(1) for $(FUZZ_SECONDS) s"
	@rc=0; PG_QUIET=1 ASAN_OPTIONS=detect_leaks=1:allocator_may_return_null=1 \
	  $(FUZZ_BUILD)/fuzz_$(1) -max_total_time=$(FUZZ_SECONDS) -print_final_stats=1 \
	    -timeout=10 -rss_limit_mb=2560 -malloc_limit_mb=$(FUZZ_MALLOC_MB) \
	    -max_len=$(MAXLEN_$(1)) -artifact_prefix=$(FUZZ_BUILD)/artifacts/$(1)- \
	    $$$$(test -f tests/fuzz/$(1).dict && echo -dict=tests/fuzz/$(1).dict) \
	    $(FUZZ_BUILD)/corpus/$(1) tests/fuzz/corpus/$(1) \
	    >$(FUZZ_BUILD)/logs/$(1).log 2>&1 || rc=$$$$?; \
	  n=$$$$(sed -n 's/^stat::number_of_executed_units: *//p' $(FUZZ_BUILD)/logs/$(1).log | tail -n 1); \
	  t=$$$$(sed -n 's/^Done [0-9]* runs in \([0-9]*\) second.*/\1/p' $(FUZZ_BUILD)/logs/$(1).log | tail -n 1); \
	  c=$$$$(ls $(FUZZ_BUILD)/corpus/$(1) | wc -l); \
	  if [ $$$$rc -eq 0 ]; then v="no finding"; else v="FINDING (exit $$$$rc, see $(FUZZ_BUILD)/logs/$(1).log)"; fi; \
	  echo "$(1): $$$${n:-?} executions in $$$${t:-?} s, corpus $$$$c, $$$$v" | tee $(FUZZ_BUILD)/logs/$(1).result; \
	  [ $$$$rc -eq 0 ] || { grep -E 'ERROR|SUMMARY|invariant|#[0-9]+ 0x' $(FUZZ_BUILD)/logs/$(1).log | head -n 30; exit 1; }
endef
$(foreach t,$(FUZZ_TARGETS),$(eval $(call run_rule,$(t))))

run: $(addprefix run-,$(FUZZ_TARGETS))
	@cat $(addprefix $(FUZZ_BUILD)/logs/,$(addsuffix .result,$(FUZZ_TARGETS))) > $(FUZZ_BUILD)/results.txt
	@echo "fuzz: results"; cat $(FUZZ_BUILD)/results.txt

clean-fuzz:
	rm -rf $(FUZZ_BUILD)

-include $(wildcard $(FUZZ_BUILD)/obj/*.d)
