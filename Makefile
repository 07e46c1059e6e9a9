# retimed: one Makefile; every output goes under $(BUILD)/.
#   make            build the libraries and retimectl
#   make check      install missing packages, build with -Werror, run every test
#   make demo       install, build, run the embedded default
#   make bench      benchmarks, figures written to docs/benchmarks.md
#   make install    PREFIX/DESTDIR aware
#   SANITIZE=1      ASan + UBSan build (in build-san/)
#   V=1             show the commands

PREFIX   ?= /usr/local
DESTDIR  ?=
CFLAGS   ?= -O2 -g
SANITIZE ?= 0
SHARED   ?= $(abspath ../shared)

ifeq ($(SANITIZE),1)
BUILD    ?= build-san
SAN_FLAGS = -fsanitize=address,undefined -fno-omit-frame-pointer \
	    -fno-sanitize-recover=undefined
else
BUILD    ?= build
SAN_FLAGS =
endif

ifeq ($(V),1)
Q =
else
Q = @
endif

CC       ?= cc
CXX      ?= c++
RT_CFLAGS = -std=c17 -D_GNU_SOURCE -Wall -Wextra -Werror -Wshadow \
	    -Wstrict-prototypes -Wmissing-prototypes -MMD -MP -I. \
	    $(SAN_FLAGS) $(CFLAGS)
RT_CXXFLAGS = -std=c++17 -D_GNU_SOURCE -Wall -Wextra -Werror -MMD -MP -I. \
	    $(SAN_FLAGS) $(CFLAGS)
RT_LDFLAGS = $(SAN_FLAGS) $(LDFLAGS)

pc_cflags = $(shell pkg-config --cflags $(1) 2>/dev/null)
pc_libs   = $(shell pkg-config --libs $(1) 2>/dev/null)
# Third-party headers as system headers: their warnings are not ours.
pc_sys    = $(patsubst -I%,-isystem %,$(call pc_cflags,$(1)))

# libcamera is optional: built when pkg-config finds it (WITH_LIBCAMERA=0
# turns it off).
WITH_LIBCAMERA ?= $(shell pkg-config --exists libcamera 2>/dev/null && echo 1 || echo 0)

# ---- sources, by layer (see DEVELOPERS.md for who may include whom) ----
BASE_SRC    := $(wildcard base/*.c)
CORE_SRC    := $(wildcard core/*.c)
FORMATS_SRC := $(wildcard formats/*.c)
VISION_SRC  := $(wildcard vision/*.c) $(wildcard vision/*.cpp)
CAPTURE_SRC := $(wildcard capture/*.c) \
	       $(if $(filter 1,$(WITH_LIBCAMERA)),$(wildcard capture/*.cpp))
VV4L2_SRC   := $(wildcard tests/vv4l2/*.c)
CTL_SRC     := $(wildcard client/retimectl/*.c)
UNIT_SRC    := $(wildcard tests/unit/test_*.c)
UNIT_LIB    := $(filter-out tests/unit/test_%.c,$(wildcard tests/unit/*.c))
BENCH_SRC   := $(wildcard tests/bench/*.c)
SYNTH_SRC   := $(wildcard tests/synth/*.c)
# The generator, scorer and machine probe, shared with test_synth and bench.
SYNTH_LIB   := tests/synth/synth_gen.c tests/synth/synth_eval.c \
	       tests/synth/synth_machine.c

obj = $(patsubst %.cpp,$(BUILD)/obj/%.o,$(patsubst %.c,$(BUILD)/obj/%.o,$(1)))

LIB_CORE    := $(BUILD)/libretime-core.a
LIB_FORMATS := $(BUILD)/libretime-formats.a
LIB_VISION  := $(BUILD)/libretime-vision.a
LIB_CAPTURE := $(BUILD)/libretime-capture.a
VV4L2_SO    := $(BUILD)/libvv4l2.so
# Everything a program of ours may link, highest layer first.
LIBS_ALL     = $(LIB_CAPTURE) $(LIB_VISION) $(LIB_FORMATS) $(LIB_CORE)
RETIMECTL   := $(BUILD)/retimectl
UNIT_BINS   := $(patsubst tests/unit/%.c,$(BUILD)/tests/%,$(UNIT_SRC))
BENCH_BIN   := $(BUILD)/tests/bench
SYNTH_BIN   := $(BUILD)/tests/synth

FORMATS_PKGS := jansson
VISION_PKGS  := opencv4 libturbojpeg
CAPTURE_PKGS := libusb-1.0 $(if $(filter 1,$(WITH_LIBCAMERA)),libcamera)
CTL_PKGS     := jansson cairo
TEST_PKGS    := cmocka jansson
LINK_PKGS    := jansson cairo $(VISION_PKGS) $(CAPTURE_PKGS)
LINK_LIBS     = $(call pc_libs,$(LINK_PKGS)) -lpthread -lm

.PHONY: all deps check check-unit check-cli check-deps demo bench install \
	clean accuracy
all: $(RETIMECTL) $(if $(VV4L2_SRC),$(VV4L2_SO))

deps:
	$(Q)sh scripts/install-deps.sh

# ---- compile ----
$(BUILD)/obj/formats/%.o: formats/%.c
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  CC      $<")
	$(Q)$(CC) $(RT_CFLAGS) $(call pc_cflags,$(FORMATS_PKGS)) -c $< -o $@

$(BUILD)/obj/vision/%.o: vision/%.cpp
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  CXX     $<")
	$(Q)$(CXX) $(RT_CXXFLAGS) $(call pc_sys,opencv4) -c $< -o $@

$(BUILD)/obj/vision/%.o: vision/%.c
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  CC      $<")
	$(Q)$(CC) $(RT_CFLAGS) $(call pc_sys,libturbojpeg) -c $< -o $@

$(BUILD)/obj/capture/%.o: capture/%.cpp
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  CXX     $<")
	$(Q)$(CXX) $(RT_CXXFLAGS) $(call pc_sys,libcamera) -c $< -o $@

$(BUILD)/obj/capture/%.o: capture/%.c
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  CC      $<")
	$(Q)$(CC) $(RT_CFLAGS) -DRT_WITH_LIBCAMERA=$(WITH_LIBCAMERA) \
		$(call pc_sys,libusb-1.0) -c $< -o $@

# The virtual V4L2 device is LD_PRELOADed: position-independent objects.
$(BUILD)/obj-pic/%.o: %.c
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  CC      $< (pic)")
	$(Q)$(CC) $(RT_CFLAGS) -fPIC -c $< -o $@

$(BUILD)/obj/client/%.o: client/%.c
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  CC      $<")
	$(Q)$(CC) $(RT_CFLAGS) $(call pc_cflags,$(CTL_PKGS)) -c $< -o $@

$(BUILD)/obj/tests/%.o: tests/%.c
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  CC      $<")
	$(Q)$(CC) $(RT_CFLAGS) -Itests $(call pc_cflags,$(TEST_PKGS)) -c $< -o $@

$(BUILD)/obj/%.o: %.c
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  CC      $<")
	$(Q)$(CC) $(RT_CFLAGS) -c $< -o $@

# ---- link ----
$(LIB_CORE): $(call obj,$(BASE_SRC) $(CORE_SRC))
	@mkdir -p $(dir $@)
	$(Q)rm -f $@ && ar rcs $@ $^

$(LIB_FORMATS): $(call obj,$(FORMATS_SRC))
	@mkdir -p $(dir $@)
	$(Q)rm -f $@ && ar rcs $@ $^

$(LIB_VISION): $(call obj,$(VISION_SRC))
	@mkdir -p $(dir $@)
	$(Q)rm -f $@ && ar rcs $@ $^

$(LIB_CAPTURE): $(call obj,$(CAPTURE_SRC))
	@mkdir -p $(dir $@)
	$(Q)rm -f $@ && ar rcs $@ $^

# The virtual V4L2 device links nothing of ours but base/ and capture/rtv.c
# (it replays recorded takes), compiled position-independent.
$(VV4L2_SO): $(patsubst %.c,$(BUILD)/obj-pic/%.o,$(VV4L2_SRC) capture/rtv.c \
		capture/frame.c $(BASE_SRC))
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  LD      $@")
	$(Q)$(CC) $(RT_LDFLAGS) -shared -o $@ $^ -ldl -lpthread

# Programs link with the C++ driver: vision/ and capture/ hold C++ shims.
$(RETIMECTL): $(call obj,$(CTL_SRC)) $(LIBS_ALL)
	@$(if $(Q),echo "  LD      $@")
	$(Q)$(CXX) $(RT_LDFLAGS) -o $@ $^ $(LINK_LIBS)

$(BUILD)/tests/test_%: $(BUILD)/obj/tests/unit/test_%.o \
		$(call obj,$(UNIT_LIB)) $(LIBS_ALL)
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  LD      $@")
	$(Q)$(CXX) $(RT_LDFLAGS) -o $@ $^ $(call pc_libs,$(TEST_PKGS)) $(LINK_LIBS)

# test_synth also links tests/synth/'s generator and scorer (before the
# libraries, so their references to core resolve).
$(BUILD)/tests/test_synth: $(BUILD)/obj/tests/unit/test_synth.o \
		$(call obj,$(UNIT_LIB) $(SYNTH_LIB)) $(LIB_FORMATS) $(LIB_CORE)
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  LD      $@")
	$(Q)$(CC) $(RT_LDFLAGS) -o $@ $^ $(call pc_libs,$(TEST_PKGS)) -lm

# test_plot also needs the plot object (client/) and cairo.
$(BUILD)/obj/tests/unit/test_plot.o: RT_CFLAGS += $(call pc_cflags,cairo)
$(BUILD)/tests/test_plot: $(BUILD)/obj/tests/unit/test_plot.o \
		$(BUILD)/obj/client/retimectl/plot.o \
		$(call obj,$(UNIT_LIB)) $(LIB_FORMATS) $(LIB_CORE)
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  LD      $@")
	$(Q)$(CC) $(RT_LDFLAGS) -o $@ $^ \
		$(call pc_libs,$(TEST_PKGS)) $(call pc_libs,cairo) -lm

$(BENCH_BIN): $(call obj,$(BENCH_SRC) $(SYNTH_LIB)) $(LIB_FORMATS) $(LIB_CORE)
	@mkdir -p $(dir $@)
	$(Q)$(CC) $(RT_LDFLAGS) -o $@ $^ $(call pc_libs,jansson) -lm

$(SYNTH_BIN): $(call obj,$(SYNTH_SRC)) $(LIB_FORMATS) $(LIB_CORE)
	@mkdir -p $(dir $@)
	$(Q)$(CC) $(RT_LDFLAGS) -o $@ $^ $(call pc_libs,jansson) -lm

# ---- checks ----
check: deps
	$(Q)$(MAKE) --no-print-directory check-deps
	$(Q)$(MAKE) --no-print-directory all $(UNIT_BINS) $(SYNTH_BIN)
	$(Q)RT_SHARED=$(SHARED) RT_BUILD=$(BUILD) sh tests/run.sh $(UNIT_BINS)

check-unit: $(UNIT_BINS)
	$(Q)RT_SHARED=$(SHARED) RT_BUILD=$(BUILD) sh tests/run.sh --unit-only $(UNIT_BINS)

# Includes only point down the layers; see DEVELOPERS.md.
check-deps:
	$(Q)sh scripts/check-deps.sh

accuracy: $(SYNTH_BIN)
	$(Q)$(SYNTH_BIN) --report docs/accuracy.md

bench: deps
	$(Q)$(MAKE) --no-print-directory $(BENCH_BIN)
	$(Q)RT_SHARED=$(SHARED) $(BENCH_BIN) --out docs/benchmarks.md

demo: deps
	$(Q)$(MAKE) --no-print-directory all
	$(Q)RT_SHARED=$(SHARED) RT_BUILD=$(BUILD) sh scripts/demo.sh

install: all
	install -Dm755 $(RETIMECTL) $(DESTDIR)$(PREFIX)/bin/retimectl
	install -Dm644 docs/man/retimectl.1 $(DESTDIR)$(PREFIX)/share/man/man1/retimectl.1

clean:
	rm -rf build build-san

-include $(shell find $(BUILD)/obj -name '*.d' 2>/dev/null)
