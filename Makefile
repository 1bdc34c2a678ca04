# buckle: build, test, benchmark and install.
#
#   make            build build/buckle
#   make run        run the default scene (paper-slow) into out/paper-slow
#   make test       layering check, unit and validation tests (Criterion, under ASan + UBSan)
#   make layering   fail when a file includes a header of a higher layer
#   make tsan       the threaded tests under ThreadSanitizer
#   make fuzz       libFuzzer harnesses of the readers, FUZZ_SECONDS each (clang)
#   make bench      benchmarks (wall time medians; never part of make test)
#   make stress     the numerical-stability stress matrix
#   make deps       install the Debian packages (as root), or print the apt-get line
#   make install    PREFIX=/usr/local DESTDIR=
#   make clean

CC      ?= cc
PREFIX  ?= /usr/local
DESTDIR ?=
BUILD   ?= build

# pkg-config modules the program links, and the Debian packages that provide
# them. Keep both lists in step; `make deps` reads DEB_PKGS.
# The GL back ends are not linked: libOSMesa.so.8 (libosmesa6) and
# libEGL.so.1 (libegl1 + Mesa's libegl-mesa0, whose llvmpipe driver is in
# libgl1-mesa-dri) are loaded with dlopen when a
# frame is drawn, so only the GL and EGL headers are needed to build.
# FreeType, cairo and fontconfig are loaded with dlopen too (render/font.c,
# plot/cairo_dl.c): only their headers are used at build time, so that
# `buckle --version` or a frames-off run maps only what the physics needs.
# libtiff (TIFF stacks, camera/tiff.c) is loaded with dlopen too: linked, its
# dependencies (libstdc++ through libLerc, libwebp, libjpeg, ...) cost every
# process several ms of relocation. FFmpeg's libraries (camera videos) are
# loaded with dlopen too (camera/video.c): their headers are used at build time.
# ISA-L (libisal-dev, runtime libisal2) gives the frame encoder igzip, a deflate
# about 5x faster than zlib's level 1 (io/deflate.c); loaded with dlopen at the
# first frame, only its header at build time. Without it frames use zlib.
PKG_MODULES  = gsl libpng zlib freetype2 cairo fontconfig \
               libavformat libavcodec libswscale libavutil libtiff-4
# GSL is linked statically (libgsl.a and libgslcblas.a, in libgsl-dev): only
# the routines buckle calls enter the binary, and no process maps and
# relocates the 2.9 MB libgsl.so.27 (`buckle --version`: 1.8 -> 1.4 ms of CPU,
# `buckle-bench startup`). libpng and zlib stay shared: they read untrusted
# images, so they take their security fixes from the system.
PKG_LINKED   = libpng zlib
GSL_LIBS     = $(shell pkg-config --libs-only-L gsl 2>/dev/null) -Wl,-Bstatic -lgsl -lgslcblas -Wl,-Bdynamic
DEB_PKGS     = pkg-config libgsl-dev libpng-dev zlib1g-dev \
               libfreetype-dev fonts-dejavu-core libcairo2-dev libfontconfig-dev \
               libgl-dev libegl-dev libosmesa6 libegl1 libegl-mesa0 libgl1-mesa-dri \
               libavformat-dev libavcodec-dev libswscale-dev libavutil-dev libtiff-dev \
               libisal-dev
DEB_TEST     = libcriterion-dev ffmpeg
DEB_FUZZ     = clang
DEB_BENCH    = libsundials-dev cmake valgrind

VERSION := $(shell cat VERSION 2>/dev/null || echo 0.0.0)

WARN     = -Wall -Wextra -Wpedantic -Wshadow -Wstrict-prototypes -Wmissing-prototypes
CPPFLAGS = -Iinclude -I$(BUILD)/gen -DBUCKLE_VERSION='"$(VERSION)"' -D_DEFAULT_SOURCE
CFLAGS  ?= -O2 -g
CFLAGS  += -std=c17 $(WARN) -MMD -MP
PKG_CFLAGS = $(shell pkg-config --cflags $(PKG_MODULES) 2>/dev/null)
PKG_LIBS   = $(shell pkg-config --libs $(PKG_LINKED) 2>/dev/null)
LDLIBS   = $(GSL_LIBS) $(PKG_LIBS) -ldl -lpthread -lm

SAN      = -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined

SRC      = $(sort $(wildcard src/*/*.c))
MAIN_SRC = src/cli/main.c
LIB_SRC  = $(filter-out $(MAIN_SRC),$(SRC))
SHADERS  = $(sort $(wildcard shaders/*.glsl))
GEN_SRC  = $(BUILD)/gen/shaders_embedded.c
TEST_SRC = $(sort $(wildcard tests/test_*.c))
TEST_SUPPORT = $(sort $(wildcard tests/support_*.c))

OBJ      = $(LIB_SRC:%.c=$(BUILD)/obj/%.o) $(BUILD)/obj/gen/shaders_embedded.o
TOBJ     = $(LIB_SRC:%.c=$(BUILD)/tobj/%.o) $(BUILD)/tobj/gen/shaders_embedded.o
# ThreadSanitizer build of the same sources, for the threaded tests
TSAN     = -fsanitize=thread -fno-omit-frame-pointer
SOBJ     = $(LIB_SRC:%.c=$(BUILD)/sobj/%.o) $(BUILD)/sobj/gen/shaders_embedded.o
TSAN_SRC = $(sort $(wildcard tests/tsan/*.c))
STESTOBJ = $(TSAN_SRC:%.c=$(BUILD)/sobj/%.o)
TESTOBJ  = $(TEST_SRC:%.c=$(BUILD)/tobj/%.o) $(TEST_SUPPORT:%.c=$(BUILD)/tobj/%.o)

.PHONY: all run test tsan fuzz fuzz-build bench stress deps install clean check-deps layering
all: $(BUILD)/buckle

$(BUILD)/buckle: $(BUILD)/obj/$(MAIN_SRC:.c=.o) $(OBJ)
	$(CC) $(CFLAGS) -o $@ $^ $(LDFLAGS) $(LDLIBS)

$(BUILD)/obj/%.o: %.c
	@mkdir -p $(dir $@)
	$(CC) $(CPPFLAGS) $(PKG_CFLAGS) $(CFLAGS) -c -o $@ $<

$(BUILD)/obj/gen/%.o: $(BUILD)/gen/%.c
	@mkdir -p $(dir $@)
	$(CC) $(CPPFLAGS) $(CFLAGS) -c -o $@ $<

# Test objects: same sources, with sanitizers.
$(BUILD)/tobj/%.o: %.c
	@mkdir -p $(dir $@)
	$(CC) $(CPPFLAGS) $(PKG_CFLAGS) $(CFLAGS) $(SAN) -c -o $@ $<

$(BUILD)/tobj/gen/%.o: $(BUILD)/gen/%.c
	@mkdir -p $(dir $@)
	$(CC) $(CPPFLAGS) $(CFLAGS) $(SAN) -c -o $@ $<

# GLSL sources are embedded as C strings so the binary runs from any directory.
# Each shaders/NAME.glsl becomes `const char bk_shader_NAME[]`, NUL-terminated,
# and bk_shader_find("NAME.glsl") looks one up (include/render/shaders.h).
$(BUILD)/sobj/%.o: %.c
	@mkdir -p $(dir $@)
	$(CC) $(CPPFLAGS) $(PKG_CFLAGS) $(CFLAGS) $(TSAN) -c -o $@ $<

$(BUILD)/sobj/gen/%.o: $(BUILD)/gen/%.c
	@mkdir -p $(dir $@)
	$(CC) $(CPPFLAGS) $(CFLAGS) $(TSAN) -c -o $@ $<

$(GEN_SRC): $(SHADERS) Makefile
	@mkdir -p $(dir $@)
	@{ echo '/* generated from shaders/ by the Makefile: do not edit */'; \
	  echo '#include <string.h>'; \
	  for f in $(SHADERS); do n=$$(basename $$f .glsl | tr -c 'A-Za-z0-9\n' _); \
	    echo "static const char bk_shader_$$n[] = {"; \
	    od -An -v -tx1 $$f | sed 's/ *\([0-9a-f][0-9a-f]\)/0x\1,/g'; \
	    echo '0};'; done; \
	  echo 'const char *bk_shader_find(const char *name);'; \
	  echo 'const char *bk_shader_find(const char *name) {'; \
	  for f in $(SHADERS); do n=$$(basename $$f .glsl | tr -c 'A-Za-z0-9\n' _); \
	    echo "  if (strcmp(name, \"$$(basename $$f)\") == 0) return bk_shader_$$n;"; done; \
	  echo '  (void)name; return NULL;'; echo '}'; } > $@.tmp && mv $@.tmp $@

# tests/support_svg.c measures text with cairo itself, so the tests link it.
$(BUILD)/buckle-tests: $(TESTOBJ) $(TOBJ)
	$(CC) $(CFLAGS) $(SAN) -o $@ $^ $(LDFLAGS) $(LDLIBS) $(shell pkg-config --libs cairo libtiff-4) -lcriterion

$(BUILD)/buckle-tsan: $(STESTOBJ) $(SOBJ)
	$(CC) $(CFLAGS) $(TSAN) -o $@ $^ $(LDFLAGS) $(LDLIBS)

# The fault-injection shim (tests/fault/): a full disk for the fault tests.
FAULT_SO = $(BUILD)/fault/enospc.so
$(FAULT_SO): tests/fault/enospc.c
	@mkdir -p $(dir $@)
	$(CC) -O2 -g -std=c17 -Wall -Wextra -shared -fPIC -o $@ $< -ldl

# The test binary also runs the CLI: tests find it through BUCKLE_BIN.
$(BUILD)/buckle-san: $(BUILD)/tobj/$(MAIN_SRC:.c=.o) $(TOBJ)
	$(CC) $(CFLAGS) $(SAN) -o $@ $^ $(LDFLAGS) $(LDLIBS)

# missing = the Debian packages among $(1) that dpkg does not list as installed.
missing = $(strip $(foreach p,$(1),$(if $(shell dpkg-query -W -f='$${Status}' $(p) 2>/dev/null | grep -q 'ok installed' && echo y),,$(p))))

# Installs only what is missing; as non-root, prints the exact command instead.
define install_pkgs
	@if [ -z "$(call missing,$(1))" ]; then echo "deps: all installed: $(1)"; \
	elif [ "$$(id -u)" = 0 ]; then \
	  echo "deps: installing $(call missing,$(1))"; \
	  apt-get update && DEBIAN_FRONTEND=noninteractive apt-get install -y $(call missing,$(1)); \
	else echo "deps: missing packages; run as root:"; \
	  echo "  sudo apt-get update && sudo apt-get install -y $(call missing,$(1))"; exit 1; fi
endef

check-deps:
	$(if $(call missing,$(DEB_PKGS) $(DEB_TEST)),$(call install_pkgs,$(DEB_PKGS) $(DEB_TEST)),@true)

deps:
	$(call install_pkgs,$(DEB_PKGS) $(DEB_TEST))

run: check-deps
	$(MAKE) --no-print-directory $(BUILD)/buckle
	$(BUILD)/buckle run paper-slow

# No file may include a header of a higher layer (README, "Architecture").
layering:
	@bash tests/layering.sh

test: check-deps layering
	$(MAKE) --no-print-directory $(BUILD)/buckle-tests $(BUILD)/buckle-san $(FAULT_SO)
	ASAN_OPTIONS=detect_leaks=1 LSAN_OPTIONS=suppressions=$(CURDIR)/tests/lsan.supp:print_suppressions=0 \
	  BUCKLE_BIN=$(BUILD)/buckle-san BUCKLE_FAULT_SO=$(CURDIR)/$(FAULT_SO) $(BUILD)/buckle-tests --jobs 2
	$(MAKE) --no-print-directory tsan

# The threaded code under ThreadSanitizer (tests/tsan/: a plain program,
# since Criterion's process arena does not start under TSan).
tsan: check-deps
	$(MAKE) --no-print-directory $(BUILD)/buckle-tsan
	TSAN_OPTIONS="halt_on_error=1 suppressions=$(CURDIR)/tests/tsan.supp" $(BUILD)/buckle-tsan

# Fuzzing (tests/fuzz/): each harness links the library built by clang with
# libFuzzer, ASan and UBSan, and runs FUZZ_SECONDS from the seeds in
# tests/fuzz/corpus/<harness>/; inputs that add coverage go to
# $(BUILD)/fuzz/corpus-<harness>/. A crash stops the run and leaves crash-*
# in tests/fuzz/corpus/<harness>/: committed, it stays a regression input
# that every later `make fuzz` runs first.
FUZZ_CC      ?= clang
FUZZ_SECONDS ?= 60
FUZZ_SAN     = -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer
FUZZ_SRC     = $(sort $(wildcard tests/fuzz/fuzz_*.c))
FUZZ_BIN     = $(FUZZ_SRC:tests/fuzz/%.c=$(BUILD)/fuzz/%)
FOBJ         = $(LIB_SRC:%.c=$(BUILD)/fobj/%.o) $(BUILD)/fobj/gen/shaders_embedded.o
FUZZ_CFLAGS  = -O1 -g -std=c17 -Wall -Wextra

$(BUILD)/fobj/%.o: %.c
	@mkdir -p $(dir $@)
	$(FUZZ_CC) $(CPPFLAGS) $(PKG_CFLAGS) $(FUZZ_CFLAGS) -fsanitize=fuzzer-no-link $(FUZZ_SAN) -c -o $@ $<

$(BUILD)/fobj/gen/%.o: $(BUILD)/gen/%.c
	@mkdir -p $(dir $@)
	$(FUZZ_CC) $(CPPFLAGS) $(FUZZ_CFLAGS) $(FUZZ_SAN) -c -o $@ $<

$(BUILD)/fuzz/%: tests/fuzz/%.c $(FOBJ)
	@mkdir -p $(dir $@)
	$(FUZZ_CC) $(CPPFLAGS) $(PKG_CFLAGS) $(FUZZ_CFLAGS) -fsanitize=fuzzer $(FUZZ_SAN) -o $@ $^ $(LDLIBS)

fuzz-build: $(FUZZ_BIN)

fuzz: check-deps
	$(if $(call missing,$(DEB_FUZZ)),$(call install_pkgs,$(DEB_FUZZ)),@true)
	$(MAKE) --no-print-directory fuzz-build
	@for f in $(FUZZ_BIN); do h=$$(basename $$f); c=tests/fuzz/corpus/$$h; w=$(BUILD)/fuzz/corpus-$$h; \
	  mkdir -p $$c $$w; \
	  echo "fuzz: $$h for $(FUZZ_SECONDS) s on $$c (log: $(BUILD)/fuzz/$$h.log)"; \
	  d=tests/fuzz/$$h.dict; [ -f $$d ] && d=-dict=$$d || d=; \
	  ASAN_OPTIONS=detect_leaks=1 $$f -max_total_time=$(FUZZ_SECONDS) -rss_limit_mb=2048 -max_len=65536 $$d \
	    -artifact_prefix=$$c/ -print_final_stats=1 $$w $$c > $(BUILD)/fuzz/$$h.log 2>&1; rc=$$?; \
	  grep -E '^stat::(number_of_executed_units|peak_rss_mb)|ERROR|SUMMARY' $(BUILD)/fuzz/$$h.log; \
	  [ $$rc = 0 ] || { echo "fuzz: $$h found a crash (kept in $$c/)"; exit 1; }; done

# Benchmarks: CVODE is a benchmark-only peer, rebuilt at -O2 from Debian's
# source package into $(CVODE_DIR) (tests/bench/cvode_build.sh adds a deb-src
# line when apt has none); buckle-bench-deb links Debian's own unoptimised
# libsundials to measure what that build costs.
# Camera frames for the memory benchmark's track case (skipped when absent).
SHARED_FRAMES ?= ../shared/data/camera-frames
CVODE_DIR    = $(BUILD)/cvode
CVODE_LIB    = $(CVODE_DIR)/lib/libsundials_cvode.a
CVODE_LINK   = -lsundials_cvode -lsundials_nvecserial -lsundials_sunmatrixband -lsundials_sunlinsolband
BENCH_CFLAGS = -Itests/bench
BENCH_LIBS   = -L$(CVODE_DIR)/lib $(CVODE_LINK)
BENCH_SRC = $(sort $(wildcard tests/bench/*.c))
BENCH_OBJ = $(BENCH_SRC:%.c=$(BUILD)/obj/%.o)
BENCH_DEB_OBJ = $(filter-out $(BUILD)/obj/tests/bench/bench_cvode.o,$(BENCH_OBJ)) $(BUILD)/obj/bench-deb/bench_cvode.o

$(CVODE_LIB): tests/bench/cvode_build.sh
	sh tests/bench/cvode_build.sh $(CVODE_DIR)

$(BUILD)/obj/tests/bench/%.o: tests/bench/%.c $(CVODE_LIB)
	@mkdir -p $(dir $@)
	$(CC) $(CPPFLAGS) $(BENCH_CFLAGS) -I$(CVODE_DIR)/include \
	  -DBENCH_CVODE_BUILD='"rebuilt at -O2 from the Debian source package"' $(PKG_CFLAGS) $(CFLAGS) -c -o $@ $<

$(BUILD)/obj/bench-deb/bench_cvode.o: tests/bench/bench_cvode.c
	@mkdir -p $(dir $@)
	$(CC) $(CPPFLAGS) $(BENCH_CFLAGS) -DBENCH_CVODE_BUILD='"Debian libsundials-dev as packaged"' \
	  $(PKG_CFLAGS) $(CFLAGS) -c -o $@ $<

$(BUILD)/buckle-bench: $(BENCH_OBJ) $(OBJ)
	$(CC) $(CFLAGS) -o $@ $^ $(LDFLAGS) $(LDLIBS) $(BENCH_LIBS)

$(BUILD)/buckle-bench-deb: $(BENCH_DEB_OBJ) $(OBJ)
	$(CC) $(CFLAGS) -o $@ $^ $(LDFLAGS) $(LDLIBS) $(CVODE_LINK)

bench: check-deps
	$(if $(call missing,$(DEB_BENCH)),$(call install_pkgs,$(DEB_BENCH)),@true)
	$(MAKE) --no-print-directory $(BUILD)/buckle $(BUILD)/buckle-bench $(BUILD)/buckle-bench-deb
	@mkdir -p out/bench
	$(BUILD)/buckle-bench-deb cvode-only | tee out/bench/cvode_builds.md
	$(BUILD)/buckle-bench cvode-only | tee -a out/bench/cvode_builds.md
	$(BUILD)/buckle-bench
	$(BUILD)/buckle-bench frames
	$(BUILD)/buckle-bench process $(BUILD)/buckle
	$(BUILD)/buckle-bench memory $(BUILD)/buckle $(SHARED_FRAMES)
	$(BUILD)/buckle-bench instructions $(BUILD)/buckle | tee out/bench/instructions.md

stress: check-deps
	$(if $(call missing,$(DEB_BENCH)),$(call install_pkgs,$(DEB_BENCH)),@true)
	$(MAKE) --no-print-directory $(BUILD)/buckle $(BUILD)/buckle-bench
	$(BUILD)/buckle-bench stress

install: $(BUILD)/buckle
	install -d $(DESTDIR)$(PREFIX)/bin
	install -m 755 $(BUILD)/buckle $(DESTDIR)$(PREFIX)/bin/buckle

clean:
	rm -rf $(BUILD)

-include $(shell find $(BUILD) -name '*.d' 2>/dev/null)
