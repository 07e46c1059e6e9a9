# retimed: one Makefile; every output goes under $(BUILD)/.
#   make            build the libraries, retimectl, retimed, the add-on
#   make check      install missing packages, build with -Werror, run every test
#   make check-systemd  the units under a real systemd, in a container
#   make demo       install, build, run the embedded default
#   make bench      benchmarks, figures written to docs/benchmarks.md
#   make install    PREFIX/DESTDIR aware
#   SANITIZE=1      ASan + UBSan build (in build-san/)
#   V=1             show the commands
#
# Sections: configuration; the names of every layer's sources and outputs
# (prerequisites are read as the file is, so all names come first); one
# section per layer, bottom to top (base/ and core/, formats/, vision/,
# capture/, protocol/ and the client library, daemon/, retimectl, the
# Blender add-on); the tests; fuzzing; and last the goals (all, install,
# check, ...), each written once.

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
# Install places (PREFIX/DESTDIR aware).
LIBDIR       ?= $(PREFIX)/lib
INCLUDEDIR   ?= $(PREFIX)/include
SBINDIR      ?= $(PREFIX)/sbin
UNITDIR      ?= $(PREFIX)/lib/systemd/system
USERUNITDIR  ?= $(PREFIX)/lib/systemd/user
SYSUSERSDIR  ?= $(PREFIX)/lib/sysusers.d
TMPFILESDIR  ?= $(PREFIX)/lib/tmpfiles.d
SYSCONFDIR   ?= /etc
CLIENT_VERSION ?= 0.1.0

.DEFAULT_GOAL := all

# ---- names: sources and outputs, by layer (DEVELOPERS.md: who may
# include whom) ----
BASE_SRC    := $(wildcard base/*.c)
CORE_SRC    := $(wildcard core/*.c)
FORMATS_SRC := $(wildcard formats/*.c)
VISION_SRC  := $(wildcard vision/*.c) $(wildcard vision/*.cpp)
ANALYSIS_SRC := $(wildcard analysis/*.c)
CAPTURE_SRC := $(wildcard capture/*.c) \
	       $(if $(filter 1,$(WITH_LIBCAMERA)),$(wildcard capture/*.cpp))
PROTOCOL_SRC := $(wildcard protocol/*.c)
CLIENT_SRC   := $(wildcard client/lib/*.c)
CLIENT_SO_SRC := $(CLIENT_SRC) $(PROTOCOL_SRC) formats/fmt_common.c base/rt_err.c \
		 base/rt_file.c
DAEMON_SRC   := $(wildcard daemon/*.c)
CTL_SRC     := $(wildcard client/retimectl/*.c)
VV4L2_SRC   := $(wildcard tests/vv4l2/*.c)
UNIT_SRC    := $(wildcard tests/unit/test_*.c)
UNIT_LIB    := $(filter-out tests/unit/test_%.c,$(wildcard tests/unit/*.c))
BENCH_SRC   := $(wildcard tests/bench/*.c)
SYNTH_SRC   := $(wildcard tests/synth/*.c)
# The generator, scorer and machine probe, shared with test_synth and bench.
SYNTH_LIB   := tests/synth/synth_gen.c tests/synth/synth_eval.c \
	       tests/synth/synth_pairs.c tests/synth/synth_preview.c \
	       tests/synth/synth_machine.c
# The live signal's accuracy report and per-frame vision benchmark.
ACCSIG_SRC  := $(wildcard tests/accuracy_signal/*.c)
BENCHVIS_SRC := $(wildcard tests/bench_vision/*.c)

obj = $(patsubst %.cpp,$(BUILD)/obj/%.o,$(patsubst %.c,$(BUILD)/obj/%.o,$(1)))

LIB_CORE    := $(BUILD)/libretime-core.a
LIB_FORMATS := $(BUILD)/libretime-formats.a
LIB_VISION  := $(BUILD)/libretime-vision.a
LIB_ANALYSIS := $(BUILD)/libretime-analysis.a
LIB_CAPTURE := $(BUILD)/libretime-capture.a
LIB_PROTOCOL := $(BUILD)/libretime-protocol.a
LIB_CLIENT   := $(BUILD)/libretime-client.a
CLIENT_SO    := $(BUILD)/libretime-client.so
CLIENT_PC    := $(BUILD)/libretime-client.pc
RETIMED      := $(BUILD)/retimed
RETIMECTL   := $(BUILD)/retimectl
VV4L2_SO    := $(BUILD)/libvv4l2.so
# Everything a program of ours may link, highest layer first.
LIBS_ALL     = $(LIB_CLIENT) $(LIB_PROTOCOL) $(LIB_CAPTURE) $(LIB_ANALYSIS) $(LIB_VISION) \
	       $(LIB_FORMATS) $(LIB_CORE)
UNIT_BINS   := $(patsubst tests/unit/%.c,$(BUILD)/tests/%,$(UNIT_SRC))
BENCH_BIN   := $(BUILD)/tests/bench
SYNTH_BIN   := $(BUILD)/tests/synth
ACCSIG_BIN  := $(BUILD)/tests/accuracy_signal
BENCHVIS_BIN := $(BUILD)/tests/bench_vision

FORMATS_PKGS := jansson
VISION_PKGS  := opencv4 libturbojpeg
CAPTURE_PKGS := libusb-1.0 $(if $(filter 1,$(WITH_LIBCAMERA)),libcamera)
DAEMON_PKGS  := jansson inih libsystemd
CTL_PKGS     := jansson cairo
TEST_PKGS    := cmocka jansson
LINK_PKGS    := jansson cairo $(VISION_PKGS) $(CAPTURE_PKGS)
LINK_LIBS     = $(call pc_libs,$(LINK_PKGS)) -lpthread -lm

.PHONY: all deps install check check-unit check-cli check-deps check-symbols \
	check-systemd demo bench bench-capture docs-gen install-client \
	install-daemon install-retimectl blender-addon clean accuracy \
	accuracy-signal bench-vision bench-preview-long

# ---- base/ and core/: libretime-core.a ----
$(BUILD)/obj/%.o: %.c
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  CC      $<")
	$(Q)$(CC) $(RT_CFLAGS) -c $< -o $@

$(LIB_CORE): $(call obj,$(BASE_SRC) $(CORE_SRC))
	@mkdir -p $(dir $@)
	$(Q)rm -f $@ && ar rcs $@ $^

# ---- formats/: libretime-formats.a ----
$(BUILD)/obj/formats/%.o: formats/%.c
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  CC      $<")
	$(Q)$(CC) $(RT_CFLAGS) $(call pc_cflags,$(FORMATS_PKGS)) -c $< -o $@

$(LIB_FORMATS): $(call obj,$(FORMATS_SRC))
	@mkdir -p $(dir $@)
	$(Q)rm -f $@ && ar rcs $@ $^

# ---- vision/: libretime-vision.a (C, and a C++ shim over OpenCV) ----
$(BUILD)/obj/vision/%.o: vision/%.cpp
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  CXX     $<")
	$(Q)$(CXX) $(RT_CXXFLAGS) $(call pc_sys,opencv4) -c $< -o $@

$(BUILD)/obj/vision/%.o: vision/%.c
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  CC      $<")
	$(Q)$(CC) $(RT_CFLAGS) $(call pc_sys,libturbojpeg) -c $< -o $@

$(LIB_VISION): $(call obj,$(VISION_SRC))
	@mkdir -p $(dir $@)
	$(Q)rm -f $@ && ar rcs $@ $^

# ---- analysis/: libretime-analysis.a (the frame analyser, above vision/,
# driven by capture/'s threads and offline extraction) ----
$(LIB_ANALYSIS): $(call obj,$(ANALYSIS_SRC))
	@mkdir -p $(dir $@)
	$(Q)rm -f $@ && ar rcs $@ $^

# ---- capture/: libretime-capture.a ----
$(BUILD)/obj/capture/%.o: capture/%.cpp
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  CXX     $<")
	$(Q)$(CXX) $(RT_CXXFLAGS) $(call pc_sys,libcamera) -c $< -o $@

$(BUILD)/obj/capture/%.o: capture/%.c
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  CC      $<")
	$(Q)$(CC) $(RT_CFLAGS) -DRT_WITH_LIBCAMERA=$(WITH_LIBCAMERA) \
		$(call pc_sys,libusb-1.0) -c $< -o $@

$(LIB_CAPTURE): $(call obj,$(CAPTURE_SRC))
	@mkdir -p $(dir $@)
	$(Q)rm -f $@ && ar rcs $@ $^

# ---- protocol/ and the client library (docs/protocol.md) ----
# libretime-protocol.a: framing, envelope, error map (daemon and clients).
# libretime-client.a: client/lib/ for retimectl (links protocol, formats,
# core too). libretime-client.so: the installed library, built from its own
# position-independent, -fvisibility=hidden objects (under obj-lib/) with
# protocol/, formats/fmt_common.c, base/rt_err.c and base/rt_file.c inside it; only what
# retime.h marks RT_CLIENT_API is exported (make check-symbols).

$(BUILD)/obj/protocol/%.o: protocol/%.c
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  CC      $<")
	$(Q)$(CC) $(RT_CFLAGS) $(call pc_cflags,jansson) -c $< -o $@

$(BUILD)/obj-lib/%.o: %.c
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  CC      $< (lib)")
	$(Q)$(CC) $(RT_CFLAGS) -fPIC -fvisibility=hidden \
		$(call pc_cflags,jansson) -c $< -o $@

$(LIB_PROTOCOL): $(call obj,$(PROTOCOL_SRC))
	@mkdir -p $(dir $@)
	$(Q)rm -f $@ && ar rcs $@ $^

$(LIB_CLIENT): $(call obj,$(CLIENT_SRC))
	@mkdir -p $(dir $@)
	$(Q)rm -f $@ && ar rcs $@ $^

$(CLIENT_SO): $(patsubst %.c,$(BUILD)/obj-lib/%.o,$(CLIENT_SO_SRC))
	@$(if $(Q),echo "  LD      $@")
	$(Q)$(CC) $(RT_LDFLAGS) -shared -Wl,-soname,libretime-client.so.1 \
		-Wl,--no-undefined -o $@ $^ $(call pc_libs,jansson) -lm

$(CLIENT_PC): client/lib/libretime-client.pc.in Makefile
	@mkdir -p $(dir $@)
	$(Q)sed -e 's|@PREFIX@|$(PREFIX)|g' -e 's|@LIBDIR@|$(LIBDIR)|g' \
		-e 's|@INCLUDEDIR@|$(INCLUDEDIR)|g' \
		-e 's|@VERSION@|$(CLIENT_VERSION)|g' $< >$@

# The shared library exports rt_client_* (its API) and nothing else.
check-symbols: $(CLIENT_SO)
	$(Q)sh client/lib/check-symbols.sh $(CLIENT_SO)

install-client: $(CLIENT_SO) $(CLIENT_PC)
	install -Dm755 $(CLIENT_SO) $(DESTDIR)$(LIBDIR)/libretime-client.so.1
	ln -sf libretime-client.so.1 $(DESTDIR)$(LIBDIR)/libretime-client.so
	install -Dm644 client/lib/retime.h $(DESTDIR)$(INCLUDEDIR)/retime.h
	install -Dm644 $(CLIENT_PC) $(DESTDIR)$(LIBDIR)/pkgconfig/libretime-client.pc
-include $(shell find $(BUILD)/obj-lib -name '*.d' 2>/dev/null)

# ---- daemon/ (retimed), systemd/, install of both ----
# retimed links protocol/, capture/, analysis/, vision/, formats/, core/ (never the
# client library), inih (retimed.conf) and libsystemd (sd_notify,
# sd_listen_fds). Units, sysusers.d/tmpfiles.d entries and man pages are
# installed under PREFIX; ExecStart follows SBINDIR.

$(BUILD)/obj/daemon/%.o: daemon/%.c
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  CC      $<")
	$(Q)$(CC) $(RT_CFLAGS) $(call pc_cflags,$(DAEMON_PKGS)) -c $< -o $@

$(RETIMED): $(call obj,$(DAEMON_SRC)) $(LIB_PROTOCOL) $(LIB_CAPTURE) \
		$(LIB_ANALYSIS) $(LIB_VISION) $(LIB_FORMATS) $(LIB_CORE)
	@$(if $(Q),echo "  LD      $@")
	$(Q)$(CXX) $(RT_LDFLAGS) -o $@ $^ $(call pc_libs,$(DAEMON_PKGS)) $(LINK_LIBS)

install-daemon: $(RETIMED)
	install -Dm755 $(RETIMED) $(DESTDIR)$(SBINDIR)/retimed
	sed 's|/usr/local/sbin/retimed|$(SBINDIR)/retimed|g' systemd/retimed.service \
		>$(BUILD)/retimed.service
	install -Dm644 $(BUILD)/retimed.service $(DESTDIR)$(UNITDIR)/retimed.service
	install -Dm644 systemd/retimed.socket $(DESTDIR)$(UNITDIR)/retimed.socket
	sed 's|/usr/local/sbin/retimed|$(SBINDIR)/retimed|g' systemd/retimed-user.service \
		>$(BUILD)/retimed-user.service
	install -Dm644 $(BUILD)/retimed-user.service $(DESTDIR)$(USERUNITDIR)/retimed.service
	install -Dm644 systemd/retimed-user.socket $(DESTDIR)$(USERUNITDIR)/retimed.socket
	install -Dm644 systemd/retimed.sysusers $(DESTDIR)$(SYSUSERSDIR)/retimed.conf
	install -Dm644 systemd/retimed.tmpfiles $(DESTDIR)$(TMPFILESDIR)/retimed.conf
	install -Dm644 docs/man/retimed.8 $(DESTDIR)$(PREFIX)/share/man/man8/retimed.8
	install -Dm644 docs/man/retimed.conf.5 $(DESTDIR)$(PREFIX)/share/man/man5/retimed.conf.5
	test -e $(DESTDIR)$(SYSCONFDIR)/retimed/retimed.conf || \
		install -Dm644 systemd/retimed.conf $(DESTDIR)$(SYSCONFDIR)/retimed/retimed.conf

# ---- retimectl (client/retimectl/): analyses videos offline too, so it
# links every library; with the C++ driver, as vision/ and capture/ hold
# C++ shims ----
$(BUILD)/obj/client/%.o: client/%.c
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  CC      $<")
	$(Q)$(CC) $(RT_CFLAGS) $(call pc_cflags,$(CTL_PKGS)) -c $< -o $@

$(RETIMECTL): $(call obj,$(CTL_SRC)) $(LIBS_ALL)
	@$(if $(Q),echo "  LD      $@")
	$(Q)$(CXX) $(RT_LDFLAGS) -o $@ $^ $(LINK_LIBS)

install-retimectl: $(RETIMECTL)
	install -Dm755 $(RETIMECTL) $(DESTDIR)$(PREFIX)/bin/retimectl
	install -Dm644 docs/man/retimectl.1 $(DESTDIR)$(PREFIX)/share/man/man1/retimectl.1

# ---- Blender add-on (client/blender/), two packagings of one package with
# a copy of the Python client in retimed_blender/vendor/ (imported
# relatively, so Blender's Python finds it without pip or sys.path edits):
# $(BUILD)/retimed_blender.zip, the legacy add-on (Blender 3.4 to 4.1:
# Edit > Preferences > Add-ons > Install; still installable on 4.2+ as a
# legacy add-on), and $(BUILD)/retimed_blender-ext.zip, the 4.2+ extension
# (blender_manifest.toml at the root; Get Extensions > Install from Disk).
BLENDER_ADDON_ZIP := $(BUILD)/retimed_blender.zip
BLENDER_EXT_ZIP   := $(BUILD)/retimed_blender-ext.zip
BLENDER_ADDON_SRC := $(wildcard client/blender/retimed_blender/*.py) \
		     $(wildcard client/python/retimed_client/*.py)
BLENDER_ADDON_DIR := $(BUILD)/blender-addon/retimed_blender
blender-addon: $(BLENDER_ADDON_ZIP) $(BLENDER_EXT_ZIP)
$(BLENDER_ADDON_ZIP): $(BLENDER_ADDON_SRC)
	@$(if $(Q),echo "  ZIP     $@")
	$(Q)rm -rf $(BUILD)/blender-addon && mkdir -p $(BLENDER_ADDON_DIR)/vendor/retimed_client
	$(Q)cp client/blender/retimed_blender/*.py $(BLENDER_ADDON_DIR)/
	$(Q)printf '"""Copies of the packages the add-on needs (make blender-addon)."""\n' \
		>$(BLENDER_ADDON_DIR)/vendor/__init__.py
	$(Q)cp client/python/retimed_client/*.py $(BLENDER_ADDON_DIR)/vendor/retimed_client/
	$(Q)rm -f $@ && cd $(BUILD)/blender-addon && python3 -m zipfile -c $(abspath $@) retimed_blender
$(BLENDER_EXT_ZIP): $(BLENDER_ADDON_ZIP) client/blender/blender_manifest.toml
	@$(if $(Q),echo "  ZIP     $@")
	$(Q)rm -rf $(BUILD)/blender-ext && mkdir -p $(BUILD)/blender-ext
	$(Q)cp -r $(BLENDER_ADDON_DIR)/. $(BUILD)/blender-ext/
	$(Q)cp client/blender/blender_manifest.toml $(BUILD)/blender-ext/
	$(Q)rm -f $@ && cd $(BUILD)/blender-ext && python3 -m zipfile -c $(abspath $@) $$(ls)

# ---- tests: unit binaries (cmocka), the virtual V4L2 device, synth,
# bench, generated videos ----
$(BUILD)/obj/tests/%.o: tests/%.c
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  CC      $<")
	$(Q)$(CC) $(RT_CFLAGS) -Itests $(call pc_cflags,$(TEST_PKGS)) -c $< -o $@

# The virtual V4L2 device is LD_PRELOADed: position-independent objects.
$(BUILD)/obj-pic/%.o: %.c
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  CC      $< (pic)")
	$(Q)$(CC) $(RT_CFLAGS) -fPIC -c $< -o $@

# The virtual V4L2 device links nothing of ours but base/ and capture/rtv.c
# (it replays recorded takes), compiled position-independent.
$(VV4L2_SO): $(patsubst %.c,$(BUILD)/obj-pic/%.o,$(VV4L2_SRC) capture/rtv.c \
		capture/frame.c $(BASE_SRC))
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  LD      $@")
	$(Q)$(CC) $(RT_LDFLAGS) -shared -o $@ $^ -ldl -lpthread

$(BUILD)/tests/test_%: $(BUILD)/obj/tests/unit/test_%.o \
		$(call obj,$(UNIT_LIB)) $(LIBS_ALL)
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  LD      $@")
	$(Q)$(CXX) $(RT_LDFLAGS) -o $@ $^ $(call pc_libs,$(TEST_PKGS)) $(LINK_LIBS)

# test_capture re-execs itself under the virtual V4L2 device.
$(BUILD)/tests/test_capture: | $(VV4L2_SO)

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

# ---- synthetic gesture videos (tests/gen/) ----
# gen-video renders clips with ground truth; rtv-convert turns any video
# into a recorded take; the bigger synthetic fixtures are generated into
# $(BUILD)/fixtures/synth/ before test_synth_video runs.
GEN_LIB      := $(filter-out tests/gen/gen_video.c tests/gen/rtv_convert.c,\
		$(wildcard tests/gen/*.c))
GEN_VIDEO    := $(BUILD)/tests/gen-video
RTV_CONVERT  := $(BUILD)/tests/rtv-convert
GEN_FIXTURES := $(BUILD)/fixtures/synth/.stamp

$(BUILD)/obj/tests/gen/%.o: RT_CFLAGS += $(call pc_sys,libturbojpeg cairo)

$(GEN_VIDEO): $(call obj,tests/gen/gen_video.c $(GEN_LIB)) $(LIB_CAPTURE) \
		$(LIB_CORE)
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  LD      $@")
	$(Q)$(CC) $(RT_LDFLAGS) -o $@ $^ $(call pc_libs,libturbojpeg cairo) \
		-lpthread -lm

$(RTV_CONVERT): $(call obj,tests/gen/rtv_convert.c $(GEN_LIB)) $(LIBS_ALL)
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  LD      $@")
	$(Q)$(CXX) $(RT_LDFLAGS) -o $@ $^ $(LINK_LIBS)

$(GEN_FIXTURES): $(GEN_VIDEO) tests/gen/fixtures.sh
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  GEN     $(dir $@)")
	$(Q)sh tests/gen/fixtures.sh $(GEN_VIDEO) $(dir $@)
	@touch $@

$(BUILD)/tests/test_synth_video: | $(GEN_FIXTURES)

$(BUILD)/obj/tests/bench_vision/%.o: RT_CFLAGS += $(call pc_sys,libturbojpeg) \
	-DRT_TJ_VERSION='"$(shell pkg-config --modversion libturbojpeg 2>/dev/null)"'
$(ACCSIG_BIN): $(call obj,$(ACCSIG_SRC) tests/synth/synth_machine.c) $(LIBS_ALL)
$(BENCHVIS_BIN): $(call obj,$(BENCHVIS_SRC) tests/synth/synth_machine.c) $(LIBS_ALL)
$(ACCSIG_BIN) $(BENCHVIS_BIN):
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  LD      $@")
	$(Q)$(CXX) $(RT_LDFLAGS) -o $@ $^ $(LINK_LIBS)

# ---- capture latency (tests/bench_capture/): live pipeline over a
# real-time replay through the virtual device; BENCH_CAPTURE_ARGS, e.g.
# "--seconds 600" for the 10-minute zero-drop run.
BENCH_CAPTURE := $(BUILD)/tests/bench-capture-latency
$(BENCH_CAPTURE): $(call obj,tests/bench_capture/latency.c) $(LIBS_ALL) \
		| $(VV4L2_SO)
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  LD      $@")
	$(Q)$(CXX) $(RT_LDFLAGS) -o $@ $^ $(LINK_LIBS)

bench-capture: $(BENCH_CAPTURE)
	$(Q)$(BENCH_CAPTURE) --vv4l2 $(VV4L2_SO) $(BENCH_CAPTURE_ARGS)

# ---- fuzzing (tests/fuzz/, docs/reliability.md "Fuzzing") ----
# libFuzzer targets, built by clang with ASan and UBSan under $(FUZZ_BUILD)
# by a sub-make of this Makefile (BUILD=$(FUZZ_BUILD) CC=clang): the
# targets link the project's own sources compiled for fuzzing, never a copy.
#   make fuzz        each target for FUZZ_SECONDS (default 120); the corpus
#                    grows in $(FUZZ_BUILD)/corpus/, seeded from
#                    tests/fuzz/corpus/; prints executions and crashes
#   make check-fuzz  each target for FUZZ_CHECK_SECONDS (15) from the seeds
#                    only, one test each in tests/run.sh's count; fails on
#                    any crash, leak, UB or hang
#   make fuzz-build  the binaries only
#   FUZZ_TARGETS="jpeg config" narrows either run to some targets.
FUZZ_BUILD   ?= build/fuzz
FUZZ_CC      ?= clang
FUZZ_CXX     ?= clang++
FUZZ_SECONDS ?= 120
FUZZ_CHECK_SECONDS ?= 15
FUZZ_TARGETS ?= protocol daemon curves_json signal_csv jpeg config rtv
FUZZ_SAN      = -fsanitize=address,undefined -fno-sanitize-recover=undefined \
		-fno-omit-frame-pointer
FUZZ_CFLAGS  ?= -O1 -g $(FUZZ_SAN) -fsanitize=fuzzer-no-link
FUZZ_BIN_DIR  = $(FUZZ_BUILD)/fuzz
FUZZ_BINS     = $(patsubst %,$(FUZZ_BIN_DIR)/fuzz_%,$(FUZZ_TARGETS))
# tests/run.sh runs programs without arguments: one wrapper per target.
FUZZ_CHECKS   = $(patsubst %,$(FUZZ_BIN_DIR)/check-fuzz_%,$(FUZZ_TARGETS))
FUZZ_LINK     = $(FUZZ_CXX) $(FUZZ_SAN) -fsanitize=fuzzer
.PHONY: fuzz check-fuzz fuzz-build fuzz-bins

fuzz-build:
	$(Q)$(MAKE) --no-print-directory BUILD=$(FUZZ_BUILD) SANITIZE=0 \
		CC=$(FUZZ_CC) CXX=$(FUZZ_CXX) CFLAGS="$(FUZZ_CFLAGS)" LDFLAGS= \
		FUZZ_TARGETS="$(FUZZ_TARGETS)" fuzz-bins

fuzz: fuzz-build
	$(Q)sh tests/fuzz/run.sh fuzz $(FUZZ_SECONDS) $(FUZZ_BUILD) $(FUZZ_TARGETS)

check-fuzz: fuzz-build
	$(Q)FUZZ_CHECK_SECONDS=$(FUZZ_CHECK_SECONDS) RT_BUILD=$(FUZZ_BUILD) \
		sh tests/run.sh --unit-only $(FUZZ_CHECKS)

# Everything below is built by the sub-make, where BUILD is $(FUZZ_BUILD).
fuzz-bins: $(FUZZ_BINS) $(FUZZ_CHECKS)
	@:

$(FUZZ_BIN_DIR)/check-fuzz_%: tests/fuzz/run.sh
	@mkdir -p $(dir $@)
	$(Q)printf '#!/bin/sh\nexec sh tests/fuzz/run.sh check "$${FUZZ_CHECK_SECONDS:-15}" %s %s\n' \
		'$(FUZZ_BUILD)' '$*' >$@ && chmod +x $@

FUZZ_OBJ = $(FUZZ_BUILD)/obj/tests/fuzz
$(FUZZ_OBJ)/fuzz_daemon.o $(FUZZ_OBJ)/fuzz_config.o: \
	RT_CFLAGS += $(call pc_cflags,$(DAEMON_PKGS))
$(FUZZ_OBJ)/fuzz_daemon.o: RT_CFLAGS += -DRT_FUZZ_FIXTURES='"$(abspath fixtures)"'
$(FUZZ_OBJ)/fuzz_jpeg.o: RT_CFLAGS += $(call pc_sys,libturbojpeg)

$(FUZZ_BIN_DIR)/fuzz_protocol: $(FUZZ_OBJ)/fuzz_protocol.o $(LIB_PROTOCOL) \
		$(LIB_FORMATS) $(LIB_CORE)
$(FUZZ_BIN_DIR)/fuzz_curves_json $(FUZZ_BIN_DIR)/fuzz_signal_csv: \
		$(FUZZ_BIN_DIR)/fuzz_%: $(FUZZ_OBJ)/fuzz_%.o $(LIB_FORMATS) $(LIB_CORE)
$(FUZZ_BIN_DIR)/fuzz_protocol $(FUZZ_BIN_DIR)/fuzz_curves_json \
		$(FUZZ_BIN_DIR)/fuzz_signal_csv:
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  LD      $@")
	$(Q)$(FUZZ_LINK) -o $@ $^ $(call pc_libs,jansson) -lm

$(FUZZ_BIN_DIR)/fuzz_jpeg: $(FUZZ_OBJ)/fuzz_jpeg.o $(LIB_CAPTURE) \
		$(LIB_ANALYSIS) $(LIB_VISION) $(LIB_CORE)
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  LD      $@")
	$(Q)$(FUZZ_LINK) -o $@ $^ $(call pc_libs,libturbojpeg)

# The .rtv reader alone (capture/rtv.c and base/).
$(FUZZ_BIN_DIR)/fuzz_rtv: $(FUZZ_OBJ)/fuzz_rtv.o $(LIB_CAPTURE) $(LIB_CORE)
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  LD      $@")
	$(Q)$(FUZZ_LINK) -o $@ $^ -lpthread

# The daemon's own main() gives way to libFuzzer's; the rest of main.c
# (reload, start-up helpers) is linked as it is.
$(FUZZ_BIN_DIR)/daemon_main.o: $(BUILD)/obj/daemon/main.o
	@mkdir -p $(dir $@)
	$(Q)objcopy --redefine-sym main=rtd_daemon_main $< $@

FUZZ_DAEMON_LIBS = $(LIB_PROTOCOL) $(LIB_CAPTURE) $(LIB_ANALYSIS) $(LIB_VISION) \
		   $(LIB_FORMATS) $(LIB_CORE)
$(FUZZ_BIN_DIR)/fuzz_daemon: $(FUZZ_OBJ)/fuzz_daemon.o \
		$(filter-out %/main.o,$(call obj,$(DAEMON_SRC))) \
		$(FUZZ_BIN_DIR)/daemon_main.o $(FUZZ_DAEMON_LIBS)
$(FUZZ_BIN_DIR)/fuzz_config: $(FUZZ_OBJ)/fuzz_config.o \
		$(BUILD)/obj/daemon/config.o $(FUZZ_DAEMON_LIBS)
$(FUZZ_BIN_DIR)/fuzz_daemon $(FUZZ_BIN_DIR)/fuzz_config:
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  LD      $@")
	$(Q)$(FUZZ_LINK) -o $@ $^ $(call pc_libs,$(DAEMON_PKGS)) $(LINK_LIBS)
# ---- end fuzzing ----

# ---- goals: each written once ----
all: $(RETIMECTL) $(if $(VV4L2_SRC),$(VV4L2_SO)) $(CLIENT_SO) $(CLIENT_PC) \
	$(RETIMED) $(BLENDER_ADDON_ZIP) $(BLENDER_EXT_ZIP)

deps:
	$(Q)sh scripts/install-deps.sh

# Under SANITIZE=1 the daemons the tests start preload the virtual camera
# (tests/vv4l2), which then loads before ASan's runtime: ASan allows that
# once told (its interceptors still serve our code).
# The fuzz targets (always ASan + UBSan, their own build) run briefly in
# the plain check, counted with the other tests; not again in SANITIZE=1.
ifeq ($(SANITIZE),1)
CHECK_ENV = ASAN_OPTIONS=verify_asan_link_order=0$${ASAN_OPTIONS:+:$$ASAN_OPTIONS}
else
CHECK_FUZZ = $(FUZZ_CHECKS)
endif

check: deps check-symbols
	$(Q)$(MAKE) --no-print-directory check-deps
	$(Q)$(MAKE) --no-print-directory all $(UNIT_BINS) $(SYNTH_BIN)
	$(if $(CHECK_FUZZ),$(Q)$(MAKE) --no-print-directory fuzz-build)
	$(Q)rc=0; $(CHECK_ENV) FUZZ_CHECK_SECONDS=$(FUZZ_CHECK_SECONDS) RT_SHARED=$(SHARED) \
		RT_BUILD=$(BUILD) sh tests/run.sh $(UNIT_BINS) $(CHECK_FUZZ) || rc=1; \
	$(MAKE) --no-print-directory check-systemd || rc=1; \
	exit $$rc

# The units under a real systemd as PID 1, in a throw-away container
# (tests/systemd/boot_test.py): about 30 s, run by check even when
# tests/run.sh failed, so that one failure does not hide the other. Skips
# loudly where no container can start. The ASan build is not what the
# units run.
ifeq ($(SANITIZE),1)
check-systemd:
	@echo "SKIP: check-systemd: SANITIZE=1 (the units run the plain build: run it without SANITIZE=1)"
else
check-systemd: all
	$(Q)RT_BUILD=$(BUILD) sh tests/systemd/check-systemd.sh
endif

check-unit: $(UNIT_BINS)
	$(Q)RT_SHARED=$(SHARED) RT_BUILD=$(BUILD) sh tests/run.sh --unit-only $(UNIT_BINS)

# Includes only point down the layers, and daemon/'s files call only as
# its file layering allows (read from their objects); see DEVELOPERS.md.
check-deps: $(call obj,$(DAEMON_SRC))
	$(Q)sh scripts/check-deps.sh $^

# The parameter lists of retimectl(1) and docs/formats.md and retimed.conf(5)'s
# ALL KEYS, from the code's tables (tests/cli/test_docs.sh fails when they
# drift).
docs-gen: $(RETIMECTL)
	$(Q)python3 scripts/gen-docs.py $(RETIMECTL)

accuracy: $(SYNTH_BIN)
	$(Q)RT_SHARED=$(SHARED) $(SYNTH_BIN) --report docs/accuracy.md

accuracy-signal: $(ACCSIG_BIN)
	$(Q)RT_SHARED=$(SHARED) $(ACCSIG_BIN) --report docs/accuracy-signal.md

bench-vision: $(BENCHVIS_BIN)
	$(Q)RT_SHARED=$(SHARED) $(BENCHVIS_BIN) --out docs/benchmarks-vision.md

# One run: the core (docs/benchmarks.md), the daemon's latency and
# requests (appended to it), the vision costs (docs/benchmarks-vision.md).
bench: deps
	$(Q)$(MAKE) --no-print-directory all $(BENCH_BIN) $(BENCH_CAPTURE) \
		$(BENCHVIS_BIN)
	$(Q)RT_SHARED=$(SHARED) $(BENCH_BIN) --out docs/benchmarks.md
	$(Q)RT_SHARED=$(SHARED) RT_BUILD=$(BUILD) python3 tests/bench/bench_daemon.py \
		--out docs/benchmarks.md
	$(Q)RT_SHARED=$(SHARED) $(BENCHVIS_BIN) --out docs/benchmarks-vision.md

# The live match preview through the daemon for 10 minutes (issue 19's
# no-drop figure; 11 minutes of real time): docs/benchmarks-preview-long.md.
bench-preview-long: deps
	$(Q)$(MAKE) --no-print-directory all
	$(Q)rm -f docs/benchmarks-preview-long.md
	$(Q)RT_SHARED=$(SHARED) RT_BUILD=$(BUILD) python3 tests/bench/bench_daemon.py \
		--only preview --preview-seconds 600 \
		--out docs/benchmarks-preview-long.md

demo: deps
	$(Q)$(MAKE) --no-print-directory all
	$(Q)RT_SHARED=$(SHARED) RT_BUILD=$(BUILD) sh scripts/demo.sh

install: all install-retimectl install-client install-daemon

clean:
	rm -rf build build-san

-include $(shell find $(BUILD)/obj -name '*.d' 2>/dev/null)
