# pipeline.mk — the phasegest preparation pipeline over a GENEA 2023 layout dataset.
#
#   make -f pipeline.mk                         built-in dataset (generated on first use)
#   make -f pipeline.mk DATA=/data/genea2023 VECTORS=/data/glove.6B.50d.txt STORE=out/genea.db
#   make -f pipeline.mk -j2                     parallel; same store contents as -j1
#   make -f pipeline.mk -k KEEP_GOING=1         a failing clip is recorded as failed, the rest go on
#
# Every stage runs once per clip and leaves a stamp under $(OUT)/stamps/ when it
# succeeded. A stamp depends on the clip's input file, the stage's executable and
# the stage's options, so make redoes exactly the affected work: touch one WAV and
# only that clip's audio stage and what depends on it run again; change
# MOTION_OPTS and the motion stage runs for every clip. Inside the store each stage
# also compares a hash of inputs + parameters + code version and skips unchanged
# clips, so a relinked binary does not recompute anything that did not change.
# Stamps are written only after the store transaction committed: a run killed at
# any moment resumes where it stopped.

OUT     ?= out
BUILD   ?= build
BIN     ?= $(BUILD)/bin
SEED    ?= 1
GEN_OPTS ?=
ifeq ($(origin DATA), undefined)
BUILTIN := 1
DATA    := $(OUT)/builtin-data
VECTORS ?= $(DATA)/glove.synth.50d.txt
endif
STORE   ?= $(OUT)/store.db
VECTORS ?=
STAMPS  := $(OUT)/stamps

# Stage options (changing one re-runs that stage for every clip).
MOTION_OPTS ?=
AUDIO_OPTS  ?=
TEXT_OPTS   ?=
BLOCKS_OPTS ?=
# The periodic autoencoder: trained once on trn (validated on val), then the
# phases of every clip with motion. The paper's settings are pg-pae's defaults
# (150 epochs, batch 512, lr 1e-4); the built-in dataset gets a short run so
# that `make demo` finishes in minutes (docs/pg-pae.md).
PAE_MODEL ?= pae
ifdef BUILTIN
PAE_OPTS ?= --epochs 10 --lr 3e-3 --log-every 0
else
PAE_OPTS ?=
endif
PHASES_OPTS ?=
# The VQ-VAE of the interlocutor codes: trained once on the training blocks of
# trn (validated on val), both roles, then the codes of every main-agent clip.
# pg-vqvae's defaults are the reference's (batch 1024, lr 1e-3, early stopping
# 20); the built-in dataset gets a short run of a narrower model so that
# `make demo` finishes in minutes (docs/pg-vqvae.md).
VQVAE_MODEL ?= vqvae
ifdef BUILTIN
VQVAE_OPTS ?= --epochs 10 --batch 32 --hidden 128 --log-every 0
else
VQVAE_OPTS ?=
endif
CODES_OPTS ?=
# The motion generator: trained once on the main-agent clips of trn (validated
# on val) after their phases and codes, with --update as the PAE and the
# VQ-VAE, and a training key file rewritten only when the key changes. Then
# every tst session is generated into $(OUT)/generated/, every val session
# into $(OUT)/generated-val/, and the val sessions' objective metrics against
# their natural motion go to $(OUT)/metrics.txt (and the store). pg-moe's
# defaults are the paper's (50 epochs, batch 2048, lr 1e-4, experts of 1024);
# the built-in dataset gets a short run of a smaller model so that
# `make demo` finishes in minutes (docs/pg-moe.md). MOE_OPTS= (empty) gives
# the paper's settings.
MOE_MODEL ?= moe
ifdef BUILTIN
MOE_OPTS ?= --epochs 12 --batch 256 --hidden 256 --enc-width 64 --lr 1e-3 --log-every 0
else
MOE_OPTS ?=
endif
GENERATE_OPTS ?=
METRICS_OPTS ?=
ifneq ($(KEEP_GOING),)
FAIL_OPT := --record-failure
endif

.PHONY: all build data stages motion audio text blocks pae phases vqvae codes moe generate metrics report clean-stamps FORCE
.DELETE_ON_ERROR:

all: build data
	@$(MAKE) --no-print-directory -f pipeline.mk stages
	@echo "pipeline: done; store $(STORE)"
	@$(MAKE) --no-print-directory -f pipeline.mk report

build:
	@$(MAKE) --no-print-directory -f Makefile BUILD=$(BUILD) all

ifdef BUILTIN
data: $(DATA)/.complete
$(DATA)/.complete: | build
	$(BIN)/pg-gendata --out $(DATA) --seed $(SEED) --force $(GEN_OPTS)
	@touch $@
else
data:
	@test -d "$(DATA)" || { echo "pipeline: DATA=$(DATA) is not a folder" >&2; exit 1; }
endif

# ---- what exists (evaluated in the inner make, after the data is there) ----
BVHS := $(sort $(wildcard $(DATA)/*/*/bvh/*.bvh))
WAVS := $(sort $(wildcard $(DATA)/*/*/wav/*.wav))
TSVS := $(sort $(wildcard $(DATA)/*/*/tsv/*.tsv))
METAS := $(sort $(wildcard $(DATA)/*/metadata.csv))
# Sessions: one per main-agent wav.
SESSIONS := $(sort $(foreach w,$(WAVS),$(patsubst %_main-agent,%,$(filter %_main-agent,$(basename $(notdir $(w)))))))

stamp = $(STAMPS)/$(1)/$(basename $(notdir $(2))).ok
MOTION_STAMPS := $(foreach f,$(BVHS),$(call stamp,motion,$(f)))
AUDIO_STAMPS  := $(foreach f,$(WAVS),$(call stamp,audio,$(f)))
TEXT_STAMPS   := $(foreach f,$(TSVS),$(call stamp,text,$(f)))
BLOCK_STAMPS  := $(foreach s,$(SESSIONS),$(STAMPS)/blocks/$(s).ok)
PAE_STAMP     := $(STAMPS)/pae.ok
PHASE_STAMPS  := $(foreach f,$(BVHS),$(call stamp,phases,$(f)))
VQVAE_STAMP   := $(STAMPS)/vqvae.ok
VQVAE_KEY     := $(OUT)/params/vqvae.key
CODES_STAMPS  := $(foreach s,$(SESSIONS),$(STAMPS)/codes/$(s)_main-agent.ok)
MOE_STAMP     := $(STAMPS)/moe.ok
MOE_KEY       := $(OUT)/params/moe.key
GEN_DIR       := $(OUT)/generated
GEN_VAL_DIR   := $(OUT)/generated-val
TST_SESSIONS  := $(filter tst_%,$(SESSIONS))
VAL_SESSIONS  := $(filter val_%,$(SESSIONS))
GENERATED     := $(foreach s,$(TST_SESSIONS),$(GEN_DIR)/$(s)_main-agent.bvh)
GENERATED_VAL := $(foreach s,$(VAL_SESSIONS),$(GEN_VAL_DIR)/$(s)_main-agent.bvh)
NATURAL_VAL   := $(filter $(foreach s,$(VAL_SESSIONS),%/$(s)_main-agent.bvh),$(BVHS))
METRICS_OUT   := $(OUT)/metrics.txt

stages: motion audio text blocks pae phases vqvae codes moe generate metrics
motion: $(MOTION_STAMPS)
audio: $(AUDIO_STAMPS)
text: $(TEXT_STAMPS)
blocks: $(BLOCK_STAMPS)
pae: $(PAE_STAMP)
phases: $(PHASE_STAMPS)
vqvae: $(VQVAE_STAMP)
codes: $(CODES_STAMPS)
moe: $(MOE_STAMP)
generate: $(GENERATED) $(GENERATED_VAL)
metrics: $(if $(GENERATED_VAL),$(if $(NATURAL_VAL),$(METRICS_OUT)))

# Options files change (and so trigger re-runs) only when the options change.
$(OUT)/params/%.opts: FORCE
	@mkdir -p $(@D)
	@printf '%s\n' '$(strip $($(shell echo $* | tr a-z A-Z)_OPTS))' > $@.new
	@if cmp -s $@.new $@; then rm -f $@.new; else mv $@.new $@; fi

# Registration first, in one transaction, so clip ids do not depend on -j order.
REGISTERED := $(STAMPS)/registered.ok
$(REGISTERED): $(METAS) $(BIN)/pg-register
	@mkdir -p $(@D)
	$(BIN)/pg-register --store $(STORE) $(DATA)
	@touch $@

# The vocabulary is imported once, before any text stage.
VOCAB_STAMP := $(STAMPS)/vocab.ok
$(VOCAB_STAMP): $(VECTORS) $(BIN)/pg-text $(REGISTERED)
	@test -n "$(VECTORS)" || { echo "pipeline: set VECTORS=path/to/glove.6B.50d.txt" >&2; exit 1; }
	$(BIN)/pg-text --store $(STORE) --vectors $(VECTORS) --import-only
	@touch $@

define motion_rule
$(call stamp,motion,$(1)): $(1) $(BIN)/pg-motion $(OUT)/params/motion.opts $(REGISTERED)
	$(BIN)/pg-motion --store $(STORE) $(FAIL_OPT) $(MOTION_OPTS) $(1)
	@mkdir -p $$(@D) && touch $$@
endef
define audio_rule
$(call stamp,audio,$(1)): $(1) $(BIN)/pg-audio $(OUT)/params/audio.opts $(REGISTERED)
	$(BIN)/pg-audio --store $(STORE) $(FAIL_OPT) $(AUDIO_OPTS) $(1)
	@mkdir -p $$(@D) && touch $$@
endef
define text_rule
$(call stamp,text,$(1)): $(1) $(BIN)/pg-text $(OUT)/params/text.opts $(VOCAB_STAMP)
	$(BIN)/pg-text --store $(STORE) --vectors $(VECTORS) $(FAIL_OPT) $(TEXT_OPTS) $(1)
	@mkdir -p $$(@D) && touch $$@
endef
# Blocks of a session need both roles' audio (beats, silences) and text
# (phrases), and the motion of both roles where it exists.
define blocks_rule
$(STAMPS)/blocks/$(1).ok: $(filter $(STAMPS)/audio/$(1)_% $(STAMPS)/text/$(1)_% $(STAMPS)/motion/$(1)_%,$(AUDIO_STAMPS) $(TEXT_STAMPS) $(MOTION_STAMPS)) $(BIN)/pg-blocks $(OUT)/params/blocks.opts
	$(BIN)/pg-blocks --store $(STORE) $(FAIL_OPT) $(BLOCKS_OPTS) --session $(1)
	@mkdir -p $$(@D) && touch $$@
endef
# The PAE trains once, after the motion of every trn and val clip, with
# --update: nothing to do when the model is complete for the same options and
# data, a killed training resumes from its last epoch, changed data or
# options train it again.
$(PAE_STAMP): $(filter $(STAMPS)/motion/trn_% $(STAMPS)/motion/val_%,$(MOTION_STAMPS)) $(BIN)/pg-pae $(OUT)/params/pae.opts
	$(BIN)/pg-pae train --store $(STORE) --name $(PAE_MODEL) --update $(PAE_OPTS)
	@mkdir -p $(@D) && touch $@
# Phases per clip with motion, from the trained model (skipped in the store
# when the model's weights and the clip's velocities are unchanged).
define phases_rule
$(call stamp,phases,$(1)): $(call stamp,motion,$(1)) $(PAE_STAMP) $(BIN)/pg-phases $(OUT)/params/phases.opts
	$(BIN)/pg-phases --store $(STORE) --model $(PAE_MODEL) $(FAIL_OPT) $(PHASES_OPTS) --clip $(basename $(notdir $(1)))
	@mkdir -p $$(@D) && touch $$@
endef
# The VQ-VAE's training key (options, training and validation data, parent),
# rewritten only when it changes: a re-run of pg-blocks that left the training
# blocks as they were does not start the trainer. The model trains with
# --update, as the PAE: nothing when complete, resume when killed, else again.
$(VQVAE_KEY): $(filter $(STAMPS)/blocks/trn_% $(STAMPS)/blocks/val_%,$(BLOCK_STAMPS)) $(BIN)/pg-vqvae $(OUT)/params/vqvae.opts
	@mkdir -p $(@D)
	@$(BIN)/pg-vqvae train --store $(STORE) --name $(VQVAE_MODEL) --print-key $(VQVAE_OPTS) > $@.new
	@if cmp -s $@.new $@; then rm -f $@.new; else mv $@.new $@; fi
$(VQVAE_STAMP): $(VQVAE_KEY)
	$(BIN)/pg-vqvae train --store $(STORE) --name $(VQVAE_MODEL) --update $(VQVAE_OPTS)
	@mkdir -p $(@D) && touch $@
# Codes per main-agent clip, from its interlocutor's motion cut by the
# session's inference blocks (skipped in the store when the model's weights,
# the blocks and the motion are unchanged).
define codes_rule
$(STAMPS)/codes/$(1)_main-agent.ok: $(STAMPS)/blocks/$(1).ok $(VQVAE_STAMP) $(BIN)/pg-codes $(OUT)/params/codes.opts
	$(BIN)/pg-codes --store $(STORE) --model $(VQVAE_MODEL) $(FAIL_OPT) $(CODES_OPTS) --clip $(1)_main-agent
	@mkdir -p $$(@D) && touch $$@
endef
$(foreach f,$(BVHS),$(eval $(call motion_rule,$(f))))
$(foreach f,$(BVHS),$(eval $(call phases_rule,$(f))))
$(foreach f,$(WAVS),$(eval $(call audio_rule,$(f))))
$(foreach f,$(TSVS),$(eval $(call text_rule,$(f))))
$(foreach s,$(SESSIONS),$(eval $(call blocks_rule,$(s))))
$(foreach s,$(SESSIONS),$(eval $(call codes_rule,$(s))))
# The motion generator reads the main-agent clips of trn and val: their
# motion and phases, their audio and text features and their codes.
MOE_INPUTS := $(foreach k,phases audio text codes,$(filter $(foreach s,trn val,$(STAMPS)/$(k)/$(s)_%_main-agent.ok),$(PHASE_STAMPS) $(AUDIO_STAMPS) $(TEXT_STAMPS) $(CODES_STAMPS)))
$(MOE_KEY): $(MOE_INPUTS) $(BIN)/pg-moe $(OUT)/params/moe.opts
	@mkdir -p $(@D)
	@$(BIN)/pg-moe train --store $(STORE) --name $(MOE_MODEL) --print-key $(MOE_OPTS) > $@.new
	@if cmp -s $@.new $@; then rm -f $@.new; else mv $@.new $@; fi
$(MOE_STAMP): $(MOE_KEY)
	$(BIN)/pg-moe train --store $(STORE) --name $(MOE_MODEL) --update $(MOE_OPTS)
	@mkdir -p $(@D) && touch $@
# A session's main agent from its own audio and text features and its
# interlocutor's codes (the BVH is written atomically: a killed run leaves
# no partial file).
define generate_rule
$(2)/$(1)_main-agent.bvh: $(MOE_STAMP) $(filter $(STAMPS)/audio/$(1)_main-agent.ok $(STAMPS)/text/$(1)_main-agent.ok $(STAMPS)/codes/$(1)_main-agent.ok,$(AUDIO_STAMPS) $(TEXT_STAMPS) $(CODES_STAMPS)) $(BIN)/pg-generate $(OUT)/params/generate.opts
	@mkdir -p $(2)
	$(BIN)/pg-generate --store $(STORE) --model $(MOE_MODEL) --session $(1) --out $(2) $(GENERATE_OPTS)
endef
$(foreach s,$(TST_SESSIONS),$(eval $(call generate_rule,$(s),$(GEN_DIR))))
$(foreach s,$(VAL_SESSIONS),$(eval $(call generate_rule,$(s),$(GEN_VAL_DIR))))
# tst has no natural main-agent motion, so the metrics compare the generated
# val sessions with their natural main-agent clips (docs/pg-generate.md).
$(METRICS_OUT): $(GENERATED_VAL) $(NATURAL_VAL) $(BIN)/pg-metrics $(OUT)/params/metrics.opts
	$(BIN)/pg-metrics $(GENERATED_VAL) --natural $(NATURAL_VAL) --store $(STORE) --name generated-val $(METRICS_OPTS) > $@.new
	@mv $@.new $@
# What the run produced: the metrics and the BVH files.
report:
	@if [ -s $(METRICS_OUT) ]; then echo "pipeline: metrics of the generated val sessions against their natural motion ($(METRICS_OUT)):"; cat $(METRICS_OUT); fi
	@echo "pipeline: generated BVH files:"; for f in $(GENERATED) $(GENERATED_VAL); do if [ -f "$$f" ]; then echo "  $$f"; fi; done

clean-stamps:
	rm -rf $(STAMPS) $(OUT)/params
