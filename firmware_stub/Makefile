# Builds the board stub three ways (build/host, build/aksen, build/ucsim) and prints the sizes.
# `make` builds what the installed tools allow; `make host|aksen|ucsim` builds one.
# AKSEN_LIB=<dir holding AkSen.rel, regc515c.h, stub.h> links the AkSen build with the real
# library instead of the empty stand-ins (docs/firmware.md, "Flashing").

CC      ?= gcc
SDCC    ?= sdcc
AKSEN_LIB ?=

BUILD   := build
CORE    := src/crc16.c src/frame.c src/command.c src/core.c
HEADERS := $(wildcard src/*.h src/*.def mcs51/*.h aksen/*.h host/*.h)

HOST_CFLAGS := -std=c89 -pedantic -Wall -Wextra -Werror -O2
SDCC_FLAGS  := -mmcs51 --model-large --stack-auto --std-c89 --Werror

# The AkSen build: the file with main() goes first on SDCC's link line.
ifeq ($(AKSEN_LIB),)
AKSEN_MAIN  := aksen/standin.c
AKSEN_LINK  :=
AKSEN_DEFS  :=
else
AKSEN_MAIN  :=
AKSEN_LINK  := $(AKSEN_LIB)/AkSen.rel
AKSEN_DEFS  := -DAKSEN_REAL_LIBRARY -I$(AKSEN_LIB)
endif
AKSEN_SRC   := $(AKSEN_MAIN) aksen/board_aksen.c mcs51/serial.c $(CORE)
UCSIM_SRC   := ucsim/board_ucsim.c mcs51/serial.c $(CORE)

rels = $(addprefix $(BUILD)/$(1)/,$(notdir $(2:.c=.rel)))

HAVE_SDCC := $(shell command -v $(SDCC) 2>/dev/null)
HAVE_CC   := $(shell command -v $(CC) 2>/dev/null)

.PHONY: all host aksen ucsim sizes clean
all:
ifneq ($(HAVE_CC),)
	@$(MAKE) --no-print-directory host
else
	@echo "warning: $(CC) not found: the host build is skipped" >&2
endif
ifneq ($(HAVE_SDCC),)
	@$(MAKE) --no-print-directory aksen ucsim
	@$(MAKE) --no-print-directory sizes
else
	@echo "warning: $(SDCC) not found: the aksen and ucsim builds are skipped" >&2
endif

host: $(BUILD)/host/aksen-host $(BUILD)/host/aksen-fuzz
aksen: $(BUILD)/aksen/aksen.ihx
ucsim: $(BUILD)/ucsim/ucsim.ihx

$(BUILD)/host/aksen-host: $(CORE) host/board_host.c host/main_host.c $(HEADERS)
	@mkdir -p $(@D)
	$(CC) $(HOST_CFLAGS) -o $@ $(CORE) host/board_host.c host/main_host.c

# The damage campaign's decoder-only entry point (tests/test_firmware_robustness.py).
$(BUILD)/host/aksen-fuzz: src/crc16.c src/frame.c host/fuzz_host.c $(HEADERS)
	@mkdir -p $(@D)
	$(CC) $(HOST_CFLAGS) -o $@ src/crc16.c src/frame.c host/fuzz_host.c

# One rule per build directory: SDCC compiles one file per call and names the .rel after it.
define sdcc_build
$(BUILD)/$(1)/%.rel: src/%.c $(HEADERS)
	@mkdir -p $$(@D)
	$(SDCC) $(SDCC_FLAGS) $(2) -c $$< -o $$@
$(BUILD)/$(1)/%.rel: mcs51/%.c $(HEADERS)
	@mkdir -p $$(@D)
	$(SDCC) $(SDCC_FLAGS) $(2) -c $$< -o $$@
$(BUILD)/$(1)/%.rel: $(1)/%.c $(HEADERS)
	@mkdir -p $$(@D)
	$(SDCC) $(SDCC_FLAGS) $(2) -c $$< -o $$@
endef
$(eval $(call sdcc_build,aksen,$(AKSEN_DEFS)))
$(eval $(call sdcc_build,ucsim,-DCORE_WATCHDOG_IN_ISR))

$(BUILD)/aksen/aksen.ihx: $(call rels,aksen,$(AKSEN_SRC))
	$(SDCC) $(SDCC_FLAGS) -o $@ $^ $(AKSEN_LINK)

$(BUILD)/ucsim/ucsim.ihx: $(call rels,ucsim,$(UCSIM_SRC))
	$(SDCC) $(SDCC_FLAGS) -o $@ $^

# The budget of the AkSen build (docs/firmware.md): code <= 8192, stack >= 64, xdata <= 512.
sizes: $(BUILD)/aksen/aksen.ihx
	@for b in aksen ucsim; do m=$(BUILD)/$$b/$$b.mem; [ -f $$m ] || continue; \
	  code=$$(awk '/ROM\/EPROM\/FLASH/ {print $$4}' $$m); \
	  xram=$$(awk '/EXTERNAL RAM/ {print $$5}' $$m); \
	  stack=$$(sed -n 's/.*with \([0-9]*\) bytes available.*/\1/p' $$m | head -1); \
	  echo "$$b: code $$code bytes, xdata $$xram bytes, stack $$stack bytes free (internal RAM)"; \
	done

clean:
	rm -rf $(BUILD)
