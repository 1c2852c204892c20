# invanim - make, make test, make demo, make bench, make cross, make install
#
#   make                 build/libinvanim.a and build/invanim
#   make test            unit and end-to-end tests (float oracle first, then fixed)
#   make test SAN=1      the same under ASan + UBSan (objects in build/san)
#   make demo            the README's first command
#   make bench           LK against OpenCV on the Middlebury pairs, bench-parse,
#                        bench-watch, bench-previs, bench-sound, bench-medium
#   make bench-previs    virtual cinematography: solving and assessment per
#                        frame (callgrind) beside rendering
#   make previs          the virtual-cinematography example into build/previs
#   make bench-parse     30 tea-ceremony grammars on a 200-segment lattice
#                        (callgrind instructions, chart bytes) and NLTK speed
#   make bench-watch     the live pipeline: recognition, speed, a 100,000-frame soak
#   make bench-keyframes from clicks to keyframes on real motion (project, fit,
#                        keyframes against the truth)
#   make bench-recognise   gestures and motion on the eigenplane against baselines
#   make bench-recognize-routines  recognising routines of real motion
#   make bench-recover   hidden legs and arms recovered from a motion database
#   make bench-medium    the medium shot end to end: a walk filmed from the hips
#                        up, fitted, tracked, its legs recovered from other walks
#   make bench-track-prior  bench-track's clips tracked with track --prior
#   make bench-sound     motion from sound: the Tang 2018 dances, leave one out
#   make dance-demo      learn from 8 dances, dance to the 9th's music, MP4
#   make test-devices    checks on real devices when there are any (GPIO chips)
#   make test-ports-new  make test against libcamera 0.7.1 and libgpiod 2.2.4,
#                        built once from ../shared/vendor (make vendor-ports)
#   make studio          the core in a web page: build/studio (clang wasm32)
#   make test-studio     its JS API and page against the CLI (node, Chromium)
#   make cross           Cortex-M0/M4 builds of the core, and the unit tests on
#                        32-bit ARM under qemu-arm
#   make install PREFIX=/usr/local
#
# Needs only a C compiler and make; optional parts say when they are skipped.

CC      ?= cc
AR      ?= ar
PREFIX  ?= /usr/local
PYTHON  ?= /usr/bin/python3
SAN     ?= 0

WARN    := -std=c99 -Wall -Wextra -Wpedantic -Werror
OPT     ?= -O3
ifeq ($(SAN),1)
B       := build/san
OPT     := -O1 -g -fno-omit-frame-pointer
SANFL   := -fsanitize=address,undefined -fno-sanitize-recover=all
else
B       := build
SANFL   :=
endif

# libgpiod for the GPIO alarm (port/ia_gpio.c only): pkg-config's libgpiod
# 1.x -> -DIA_GPIO_LIBGPIOD=1, 2.x or later -> =2, absent (or GPIOD=0) ->
# none, the kernel's GPIO character device interface directly.
PKG_CONFIG ?= pkg-config
GPIOD   ?= auto
ifeq ($(GPIOD),0)
GPIOD_API :=
else
GPIOD_API := $(shell v=$$($(PKG_CONFIG) --modversion libgpiod 2>/dev/null) && m=$${v%%.*} && \
               if [ "$$m" = 1 ]; then echo 1; elif [ "$$m" -ge 2 ] 2>/dev/null; then echo 2; fi)
endif
ifneq ($(GPIOD_API),)
GPIOD_CFLAGS := $(strip -DIA_GPIO_LIBGPIOD=$(GPIOD_API) $(shell $(PKG_CONFIG) --cflags libgpiod))
GPIOD_LIBS   := $(strip $(shell $(PKG_CONFIG) --libs libgpiod))
else
GPIOD_CFLAGS :=
GPIOD_LIBS   :=
endif

CFLAGS_ALL = $(WARN) $(OPT) $(SANFL) -I. -Iport $(CFLAGS)
LDLIBS_ALL = $(SANFL) $(GPIOD_LIBS) -lm $(LDFLAGS)

CORE_DEPS := invanim.h invanim.c $(wildcard *.inc)
PORT_SRC  := $(wildcard port/*.c)
PORT_HDR  := $(wildcard port/*.h)
CLI_SRC   := $(wildcard examples/invanim/*.c)
CLI_HDR   := $(wildcard examples/invanim/*.h)
TEST_SRC  := $(wildcard tests/test_*.c)
TEST_NAMES:= $(patsubst tests/%.c,%,$(TEST_SRC))

PORT_OBJ   := $(patsubst port/%.c,$(B)/obj/port/%.o,$(PORT_SRC))
PORT_OBJ_F := $(patsubst port/%.c,$(B)/objf/port/%.o,$(PORT_SRC))
CLI_OBJ    := $(patsubst examples/invanim/%.c,$(B)/obj/cli/%.o,$(CLI_SRC))
TEST_BIN   := $(addprefix $(B)/tests/,$(TEST_NAMES))
TEST_BIN_F := $(addsuffix _float,$(TEST_BIN))

.PHONY: bench-sound dance-demo
.PHONY: all lib cli test test-config test-devices test-devices-gpio FORCE demo bench bench-watch bench-fk bench-fit bench-track bench-track-prior bench-recover bench-parse bench-recognise bench-recognize-routines fuzz cross install clean check-cxx test-float bench-previs previs

all: $(B)/libinvanim.a $(B)/invanim $(B)/examples/tea check-cxx

lib: $(B)/libinvanim.a

$(B)/obj/invanim.o: $(CORE_DEPS)
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS_ALL) -c invanim.c -o $@

$(B)/objf/invanim.o: $(CORE_DEPS)
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS_ALL) -DINVANIM_FLOAT -c invanim.c -o $@

$(B)/obj/port/%.o: port/%.c $(PORT_HDR) invanim.h
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS_ALL) $(PORT_CFLAGS) -c $< -o $@

$(B)/objf/port/%.o: port/%.c $(PORT_HDR) invanim.h
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS_ALL) $(PORT_CFLAGS) -DINVANIM_FLOAT -c $< -o $@

# Only the GPIO port sees libgpiod.
$(B)/obj/port/ia_gpio.o $(B)/objf/port/ia_gpio.o: PORT_CFLAGS = $(GPIOD_CFLAGS)

# The build's configuration: the compilers, the flags and which optional
# packages were found (libgpiod's API, libcamera).  Every object depends on
# it, so installing libcamera-dev or libgpiod-dev, or building with other
# CFLAGS, rebuilds what that changes instead of linking objects built
# without it.  Rewritten only when it differs (expanded when the recipe
# runs, after the libcamera section has added its flags).
CONFIG_Q = '$(subst ','\'',$(CC) | $(IA_CXX) | $(CFLAGS_ALL) | $(LDLIBS_ALL) | $(GPIOD_CFLAGS) | $(HAVE_LIBCAMERA) $(LIBCAMERA_CFLAGS))'
$(B)/config.flags: FORCE
	@mkdir -p $(dir $@)
	@printf '%s\n' $(CONFIG_Q) | cmp -s - $@ || printf '%s\n' $(CONFIG_Q) > $@
FORCE:

$(B)/libinvanim.a: $(B)/obj/invanim.o $(PORT_OBJ)
	@rm -f $@
	$(AR) rcs $@ $^

$(B)/libinvanim_float.a: $(B)/objf/invanim.o $(PORT_OBJ_F)
	@rm -f $@
	$(AR) rcs $@ $^

$(B)/obj/cli/%.o: examples/invanim/%.c $(CLI_HDR) $(PORT_HDR) invanim.h
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS_ALL) -D_POSIX_C_SOURCE=200809L -Iexamples/invanim -c $< -o $@

$(B)/invanim: $(CLI_OBJ) $(B)/libinvanim.a
	$(CC) $(CFLAGS_ALL) -o $@ $(CLI_OBJ) $(B)/libinvanim.a $(LDLIBS_ALL)

# The same CLI on the float build: the oracle tests/pcfg_ref.py holds to 1e-9.
CLI_OBJ_F := $(patsubst examples/invanim/%.c,$(B)/objf/cli/%.o,$(CLI_SRC))

$(B)/objf/cli/%.o: examples/invanim/%.c $(CLI_HDR) $(PORT_HDR) invanim.h
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS_ALL) -DINVANIM_FLOAT -D_POSIX_C_SOURCE=200809L -Iexamples/invanim -c $< -o $@

$(B)/invanim_float: $(CLI_OBJ_F) $(B)/libinvanim_float.a
	$(CC) $(CFLAGS_ALL) -o $@ $(CLI_OBJ_F) $(B)/libinvanim_float.a $(LDLIBS_ALL)

# Small programs under examples/ (each a readable use of the core API).
$(B)/examples/%: examples/%.c $(B)/libinvanim.a
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS_ALL) -o $@ $< $(B)/libinvanim.a $(LDLIBS_ALL)

$(B)/examples/tea: examples/tea/tea.c $(B)/libinvanim.a
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS_ALL) -o $@ $< $(B)/libinvanim.a $(LDLIBS_ALL)

# The public header must also compile as C++.
$(B)/cxx.ok: invanim.h $(PORT_HDR)
	@mkdir -p $(dir $@)
	@if command -v c++ >/dev/null 2>&1; then \
	  printf '#include "invanim.h"\n' > $(B)/cxx_check.cpp; \
	  for h in $(PORT_HDR); do printf '#include "%s"\n' "$$h" >> $(B)/cxx_check.cpp; done; \
	  printf 'int main(){return ia_strerror(IA_OK)[0]==0;}\n' >> $(B)/cxx_check.cpp; \
	  c++ -std=c++11 -Wall -Wextra -Wpedantic -Werror -I. -fsyntax-only $(B)/cxx_check.cpp && touch $@; \
	else echo "check-cxx: skipped (no c++ compiler)"; touch $@; fi

check-cxx: $(B)/cxx.ok

# ---- libcamera (port/ia_libcamera.cpp, C++17 behind port/ia_libcamera.h) --
# When `pkg-config --exists libcamera` and the C++ compiler (IA_CXX, default
# c++; clang++ when CC is clang) are both there: port/ia_libcamera.cpp goes
# into build/libinvanim.a and the float library, every C file is compiled
# with -DIA_HAVE_LIBCAMERA (port/ia_libcamera_stub.c then compiles to
# nothing), and every link (CLI, tests, tools) gets libcamera, libstdc++ and
# pthread; invanim.pc gets them in Requires.private / Libs.private.
# Otherwise port/ia_libcamera_stub.c provides the API (open says the build
# has no libcamera support).  SAN=1 compiles the .cpp with the sanitizers too.
# tests/test_libcamera_queue.cpp (hand-off queue, camera choice, format
# order; no libcamera needed) builds and runs under `make test` whenever the
# C++ compiler exists.  `make test-libcamera-devices` grabs 5 frames from the
# first camera (skipped with a message when libcamera lists none).
IA_CXX    ?= $(if $(findstring clang,$(CC)),clang++,c++)
CXXWARN   := -Wall -Wextra -Wpedantic -Werror
HAVE_CXX  := $(shell command -v $(IA_CXX) >/dev/null 2>&1 && echo 1)
HAVE_LIBCAMERA := $(if $(HAVE_CXX),$(shell pkg-config --exists libcamera 2>/dev/null && echo 1))
ifeq ($(HAVE_LIBCAMERA),1)
LIBCAMERA_CFLAGS := $(shell pkg-config --cflags libcamera)
LIBCAMERA_LIBS   := $(shell pkg-config --libs libcamera)
CFLAGS_ALL += -DIA_HAVE_LIBCAMERA=1
LDLIBS_ALL += $(LIBCAMERA_LIBS) -lstdc++ -lpthread
PC_REQUIRES_PRIVATE := libcamera
PC_LIBS_PRIVATE     := $(GPIOD_LIBS) -lm -lstdc++ -lpthread
# C++17, or C++20 when libcamera's headers need it (newer ones use std::span);
# probed only when the .cpp is compiled.
LC_STD = $(shell printf '\043include <libcamera/camera.h>\n\043include <libcamera/framebuffer.h>\n' | \
  $(IA_CXX) -std=c++17 $(LIBCAMERA_CFLAGS) -fsyntax-only -x c++ - >/dev/null 2>&1 && echo -std=c++17 || echo -std=c++20)
LC_DEPS := port/ia_libcamera.cpp port/ia_libcamera_impl.hpp $(PORT_HDR) invanim.h
# The C driver links the programs; clang's then lacks UBSan's C++ (vptr) runtime.
LC_SANFL := $(SANFL) $(if $(SANFL),-fno-sanitize=vptr $(if $(findstring clang,$(IA_CXX)),-fno-sanitize=function))

$(B)/obj/port/ia_libcamera.o: $(LC_DEPS)
	@mkdir -p $(dir $@)
	$(IA_CXX) $(CXXWARN) $(LC_STD) $(OPT) $(LC_SANFL) -I. -Iport $(LIBCAMERA_CFLAGS) -DIA_HAVE_LIBCAMERA=1 $(CXXFLAGS) -c $< -o $@

$(B)/objf/port/ia_libcamera.o: $(LC_DEPS)
	@mkdir -p $(dir $@)
	$(IA_CXX) $(CXXWARN) $(LC_STD) $(OPT) $(LC_SANFL) -I. -Iport $(LIBCAMERA_CFLAGS) -DIA_HAVE_LIBCAMERA=1 -DINVANIM_FLOAT $(CXXFLAGS) -c $< -o $@

$(B)/libinvanim.a: $(B)/obj/port/ia_libcamera.o
$(B)/libinvanim_float.a: $(B)/objf/port/ia_libcamera.o
else
PC_REQUIRES_PRIVATE :=
PC_LIBS_PRIVATE     := $(GPIOD_LIBS) -lm
endif

ifeq ($(HAVE_CXX),1)
LC_TEST_BIN  := $(B)/tests/test_libcamera_queue
LC_TEST_NOTE := :
$(B)/tests/test_libcamera_queue: tests/test_libcamera_queue.cpp port/ia_libcamera_impl.hpp port/ia_libcamera.h
	@mkdir -p $(dir $@)
	$(IA_CXX) $(if $(HAVE_LIBCAMERA),$(LC_STD),-std=c++17) $(CXXWARN) $(OPT) $(SANFL) -I. -Iport $(if $(HAVE_LIBCAMERA),$(LIBCAMERA_CFLAGS) -DIA_HAVE_LIBCAMERA=1) $(CXXFLAGS) -o $@ $< -lpthread $(SANFL) $(LDFLAGS)
else
LC_TEST_BIN  :=
LC_TEST_NOTE := echo "test_libcamera_queue: skipped (no C++ compiler $(IA_CXX))"
endif

$(B)/obj/invanim.o $(B)/objf/invanim.o $(PORT_OBJ) $(PORT_OBJ_F) $(CLI_OBJ) $(CLI_OBJ_F): $(B)/config.flags
$(B)/obj/port/ia_libcamera.o $(B)/objf/port/ia_libcamera.o $(LC_TEST_BIN) $(B)/cxx.ok: $(B)/config.flags

.PHONY: test-libcamera-devices
test-libcamera-devices: $(B)/tests/test_libcamera
	@$(B)/tests/test_libcamera --device
# ---- end of libcamera ---------------------------------------------------

$(B)/tests/%: tests/%.c tests/test.h $(wildcard tests/*.h) $(B)/libinvanim.a
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS_ALL) -D_POSIX_C_SOURCE=200809L -o $@ $< $(B)/libinvanim.a $(LDLIBS_ALL)

$(B)/tests/%_float: tests/%.c tests/test.h $(wildcard tests/*.h) $(B)/libinvanim_float.a
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS_ALL) -D_POSIX_C_SOURCE=200809L -DINVANIM_FLOAT -o $@ $< $(B)/libinvanim_float.a $(LDLIBS_ALL)

# The recognition tools recognise_small.sh runs (defined before `test`: make
# expands a rule's prerequisites where it reads the rule).
REC_TOOLS := $(B)/bench_dollar $(B)/dtw_baseline $(B)/bench_classify

# The GPIO port's libgpiod backends against fake libraries, whatever is
# installed: port/ia_gpio.c built with IA_GPIO_LIBGPIOD=1 (2) and
# tests/fake_gpiod1/gpiod.h (fake_gpiod2/gpiod.h), linked with
# tests/fake_gpiod1.c (2), running tests/test_gpio.c with IA_GPIO_TEST_FAKE.
# Where a real libgpiod header is installed, the fake of that version is
# also compiled against it (a declaration that drifted fails the build).
GPIO_FAKES := $(B)/tests/test_gpio_fake1 $(B)/tests/test_gpio_fake2
GPIO_FAKE_CHECK := $(if $(GPIOD_API),$(B)/obj/gpio_fake$(GPIOD_API)/fake_gpiod_real_header.o)

.PRECIOUS: $(B)/obj/gpio_fake%/ia_gpio.o $(B)/obj/gpio_fake%/fake_gpiod.o

$(B)/obj/gpio_fake%/ia_gpio.o: port/ia_gpio.c $(PORT_HDR) invanim.h tests/fake_gpiod%/gpiod.h $(B)/config.flags
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS_ALL) -Itests/fake_gpiod$* -DIA_GPIO_LIBGPIOD=$* -c $< -o $@

$(B)/obj/gpio_fake%/fake_gpiod.o: tests/fake_gpiod%.c tests/fake_gpiod.h tests/fake_gpiod%/gpiod.h $(B)/config.flags
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS_ALL) -D_POSIX_C_SOURCE=200809L -Itests -Itests/fake_gpiod$* -c $< -o $@

$(B)/obj/gpio_fake%/fake_gpiod_real_header.o: tests/fake_gpiod%.c tests/fake_gpiod.h $(B)/config.flags
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS_ALL) -D_POSIX_C_SOURCE=200809L -Itests $(shell $(PKG_CONFIG) --cflags libgpiod) -c $< -o $@

$(B)/tests/test_gpio_fake%: tests/test_gpio.c tests/test.h tests/fake_gpiod.h $(B)/obj/gpio_fake%/ia_gpio.o $(B)/obj/gpio_fake%/fake_gpiod.o $(B)/libinvanim.a
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS_ALL) -D_POSIX_C_SOURCE=200809L -DIA_GPIO_TEST_FAKE=$* -Itests -o $@ $< \
	  $(B)/obj/gpio_fake$*/ia_gpio.o $(B)/obj/gpio_fake$*/fake_gpiod.o $(B)/libinvanim.a $(SANFL) -lm $(LDFLAGS)

# Float builds first: they write the oracle the fixed builds compare with.
test: $(TEST_BIN_F) $(TEST_BIN) $(LC_TEST_BIN) $(GPIO_FAKES) $(GPIO_FAKE_CHECK) $(B)/invanim $(B)/invanim_float $(B)/y4m_loop $(B)/eval_track $(B)/eval_recover $(B)/examples/tea $(B)/make_routine $(REC_TOOLS) check-cxx
	@$(LC_TEST_NOTE)
	@IA_BUILD=$(B) PYTHON=$(PYTHON) sh tests/run.sh $(B) $(TEST_BIN_F) $(TEST_BIN) $(LC_TEST_BIN) $(GPIO_FAKES) tests/cli_test.sh tests/prim_cli_test.sh tests/eval_track_test.sh tests/track_small.sh tests/routines_small.sh tests/recognise_small.sh tests/pcfg_ref.sh tests/watch_cli_test.sh tests/bad_inputs.sh tests/newcomer_test.sh tests/recover_test.sh tests/medium_small.sh tests/prior_test.sh tests/previs_test.sh tests/sound_cli_test.sh tests/warp_test.sh $(PORT_E2E)

# ---- the ports end to end, and against what boards ship ----------------
# tests/gpio_emul_test.sh: the GPIO alarm through every backend this build
# has (uapi and libgpiod 1.x or 2.x) on an emulation of the kernel's GPIO
# character device (tests/gpio_emul.c, an LD_PRELOAD shim): line values and
# pulse lengths from the emulated chip's log, busy and release rules,
# tests/gpio_devices.sh, watch stopped by signals.  tests/watch_stop_test.sh:
# watch stopped by SIGINT/SIGTERM on a file, a pipe (file:-).
# tests/libcamera_virtual_test.sh: watch --source libcamera on libcamera's
# virtual camera fed a rendered clip against --source file: (skipped unless
# this build's libcamera has the virtual pipeline and the test fixture of
# tests/libcamera_virtual.patch, as make test-ports-new's has).
PORT_E2E := tests/gpio_emul_test.sh tests/watch_stop_test.sh tests/libcamera_virtual_test.sh
test: $(B)/tests/libgpio_emul.so $(B)/gpio_probe $(B)/y4m_frames $(B)/tests/test_libcamera

$(B)/tests/libgpio_emul.so: tests/gpio_emul.c $(B)/config.flags
	@mkdir -p $(dir $@)
	$(CC) -std=c99 -Wall -Wextra -Wpedantic -Werror -O2 -fPIC -shared -o $@ $< -ldl -lpthread

$(B)/y4m_frames: tests/y4m_frames.c $(B)/libinvanim.a
	$(CC) $(CFLAGS_ALL) -D_POSIX_C_SOURCE=200809L -o $@ $< $(B)/libinvanim.a $(LDLIBS_ALL)

# make vendor-ports: libcamera 0.7.1 (virtual pipeline, with the test
# fixture tests/libcamera_virtual.patch) and libgpiod 2.2.4 built from
# VENDOR's snapshots into build/vendor (once; reused while the snapshots,
# the patch and the options are unchanged); skipped without VENDOR.
# make test-ports-new: make test in build/new against them (pkg-config
# finds them first, an rpath makes the programs load them), the end-to-end
# port tests required to run there (not to skip); the test libcamera's
# "Could not open any dma-buf provider" on each start (why the fixture
# hands out memfd buffers) is silenced.
VENDOR ?= ../shared/vendor
.PHONY: vendor-ports test-ports-new
vendor-ports:
	@JOBS=2 sh tests/vendor_ports.sh build/vendor $(VENDOR)

test-ports-new: vendor-ports
	@if [ ! -f build/vendor/ports.env ]; then echo "test-ports-new: skipped (no ports built: see above)"; exit 0; fi; \
	. build/vendor/ports.env; \
	echo "test-ports-new: build/new against libcamera $$IA_VENDOR_LIBCAMERA and libgpiod $$IA_VENDOR_LIBGPIOD"; \
	PKG_CONFIG_PATH="$$IA_VENDOR_PKG_CONFIG_PATH" IA_EXPECT_PORTS=libcamera-virtual,gpiod2 \
	LIBCAMERA_LOG_LEVELS='*:ERROR,DmaBufAllocator:FATAL' \
	  $(MAKE) --no-print-directory test B=build/new LDFLAGS="-Wl,-rpath,$$IA_VENDOR_RPATH"

# A small-board option set through INVANIM_CONFIG_FILE (tests/config_small.h):
# the core, ports, CLI and tests all build with it, and the tests that do not
# assume the default window and level counts pass.
CONFIG_TESTS := test_numerics test_dense test_images test_ports test_prim
test-config:
	@$(MAKE) --no-print-directory B=build/config \
	  CFLAGS='-DINVANIM_CONFIG_FILE=\"tests/config_small.h\"' \
	  build/config/invanim $(addprefix build/config/tests/,$(addsuffix _float,$(CONFIG_TESTS)) $(CONFIG_TESTS))
	@IA_BUILD=build/config sh tests/run.sh build/config \
	  $(addprefix build/config/tests/,$(addsuffix _float,$(CONFIG_TESTS)) $(CONFIG_TESTS))

demo: $(B)/invanim
	@sh examples/demo.sh $(B)

# make test-readme: every sh block of README.md run as written, in order,
# in a fresh copy of the tree with ../shared beside it (tests/readme_test.sh;
# the block's `make test` line is left to make test itself).
.PHONY: test-readme
test-readme:
	@sh tests/readme_test.sh

# The virtual-cinematography example (examples/previs/run.sh): the cut, its
# storyboard, cameras and assessment in build/previs (MP4/PNG with ffmpeg).
previs: $(B)/invanim
	@sh examples/previs/run.sh $(B)

bench: $(B)/invanim $(B)/bench_parse $(B)/bench_parse_float
	@sh tests/bench.sh $(B) $(PYTHON)
	@sh tests/bench_parse.sh $(B) $(PYTHON)
	@$(MAKE) --no-print-directory bench-watch
	@$(MAKE) --no-print-directory bench-keyframes
	@$(MAKE) --no-print-directory bench-previs
	@$(MAKE) --no-print-directory bench-sound
	@$(MAKE) --no-print-directory bench-medium

# From clicks to keyframes on real motion: frames of the bench-track clips
# projected (invanim project), fitted from the pose 0.2 s earlier (fit),
# turned into BVH (keyframes) and compared with the truth; all joints and 6
# clicked (tests/bench_keyframes.sh; skipped without ../shared/data).
.PHONY: bench-keyframes
bench-keyframes: $(B)/invanim
	@sh tests/bench_keyframes.sh $(B)

# Virtual cinematography's cost (tests/bench_previs.sh): callgrind
# instructions per output frame of camera solving and assessment beside
# rendering's, on the example scene at 640x360 (skipped without
# ../shared/data or valgrind).
bench-previs: $(B)/invanim
	@sh tests/bench_previs.sh $(B)

# Keyframe fitting against the issue's target (mean 3-D joint error <= 2%
# of body height, 1-pixel noise): the real-clip fits of test_fit, from
# perturbed poses and from the pose 0.4 s earlier (the previous keyframe).
bench-fit: $(B)/tests/test_fit $(B)/tests/test_fit_prior
	@$(B)/tests/test_fit 2>/dev/null | grep -E "fits;|centroid-aligned|target|all clips|0.4 s earlier"
	@$(B)/tests/test_fit_prior --all 2>/dev/null | grep -E "^fit prior"
	@sh tests/bench_prior_cost.sh $(B)

# Motion from sound (the paper's 5.3) on the Tang 2018 dances: leave one
# dance out over the 9, the paper's eq. (10) against the models with the
# beat and motion terms, the full (drive) model's choices made by leave one
# out inside the training dances (speed, joint limits, speed-power
# correlation, tempo, beat alignment; instructions per frame under
# callgrind; about 25 minutes on 2 cores).  Skipped without ../shared/data
# or numpy.
bench-sound: $(B)/invanim $(B)/sound_features
	@$(PYTHON) tests/bench_sound.py $(B)

$(B)/sound_features: tests/sound_features.c $(B)/libinvanim.a
	$(CC) $(CFLAGS_ALL) -D_POSIX_C_SOURCE=200809L -o $@ $< $(B)/libinvanim.a $(LDLIBS_ALL)

dance-demo: $(B)/invanim
	@sh examples/dance/dance-demo.sh $(B)

# Fuzz every parser of untrusted input and every string the command line
# parses with libFuzzer under ASan + UBSan (clang; tests/fuzz.sh: one binary
# per target, seed corpora made at fuzz time from ../shared/data and the
# tool's own outputs).  FUZZ_SECONDS per target (default 60), FUZZ_PAR
# targets at once (default 1), FUZZ_TARGETS to choose (default all).
FUZZ_SECONDS ?= 60
FUZZ_PAR     ?= 1
fuzz: $(B)/invanim
	@FUZZ_SECONDS=$(FUZZ_SECONDS) FUZZ_PAR=$(FUZZ_PAR) IA_DATA=$(IA_DATA) sh tests/fuzz.sh $(B) $(FUZZ_TARGETS)

# FK speed, and invanim fk against Blender's own BVH importer on every file
# in ../shared/data/mocap (skipped when blender is not installed).
bench-fk: $(B)/invanim $(B)/bench_fk
	@sh tests/bench_fk.sh $(B)

$(B)/bench_fk: tests/bench_fk.c $(B)/libinvanim.a
	$(CC) $(CFLAGS_ALL) -D_POSIX_C_SOURCE=200809L -o $@ $< $(B)/libinvanim.a $(LDLIBS_ALL)

# Tracking on real motion (issue 4, item 7): CMU and Bandai clips from
# ../shared/data/mocap rendered textured with sensor noise, keyframes every
# 12 frames, `invanim track` with and without drift correction and with the
# ground constraint, scored by eval_track against the truth and against the
# keyframe-only baseline (skipped without the data; --small: the make-test case).
bench-track: $(B)/invanim $(B)/eval_track
	@sh tests/bench_track.sh $(B)

# The motion-database prior on bench-track's clips (track --prior, the
# database never the clip: see tests/bench_track.sh), against the runs
# without it; mean, max and p95 against the issue's targets.
.PHONY: bench-track-prior
bench-track-prior: $(B)/invanim $(B)/eval_track
	@IA_BENCH_PRIOR=1 sh tests/bench_track.sh $(B)

# The tracker against its keyframes on slow motion (waves, raises): the
# tracked mean at most the slerped keyframes' + 0.5% of body height.
.PHONY: bench-track-slow
bench-track-slow: $(B)/invanim $(B)/eval_track
	@sh tests/bench_track.sh $(B) --slow

# Primitives and grammars on real motion (issue 5, item 6): routines built
# from Bandai Namco clips (tests/make_routine), primitives learned from the
# other takes, `invanim recognize` against one grammar per routine; routine
# accuracy, cuts near the true joins, per-segment labels, timings (skipped
# without ../shared/data; --small is the make-test case).
bench-recognize-routines: $(B)/invanim $(B)/make_routine
	@$(PYTHON) tests/bench_routines.py $(B)

$(B)/make_routine: tests/make_routine.c tests/slurp.h $(B)/libinvanim.a
	$(CC) $(CFLAGS_ALL) -D_POSIX_C_SOURCE=200809L -o $@ $< $(B)/libinvanim.a $(LDLIBS_ALL)

# Hidden limbs recovered from a motion database (the paper's 5.1): Bandai
# clips with the legs (and, on walks and runs, the arms) hidden, recovered
# by invanim recover from the same action's takes in the other styles
# (leave one style out), scored by eval_recover against the truth and the
# database's mean pose; --tune prints the grid the defaults were chosen on.
bench-recover: $(B)/invanim $(B)/eval_recover $(B)/bench_db
	@sh tests/bench_recover.sh $(B)
# The medium shot end to end (the paper's Fig. 8; tests/medium_shot.sh):
# Bandai walks rendered from the hips up, keyframes fitted from the joints
# in the image, tracked, the legs recovered from the other styles' walks;
# the legs' and the visible parts' errors per clip, held out.
.PHONY: bench-medium
bench-medium: $(B)/invanim $(B)/eval_recover
	@sh tests/medium_shot.sh $(B)
$(B)/eval_recover $(B)/bench_db: $(B)/%: tests/%.c tests/slurp.h $(B)/libinvanim.a
	$(CC) $(CFLAGS_ALL) -D_POSIX_C_SOURCE=200809L -o $@ $< $(B)/libinvanim.a $(LDLIBS_ALL)
$(B)/eval_track: tests/eval_track.c $(B)/libinvanim.a
	$(CC) $(CFLAGS_ALL) -D_POSIX_C_SOURCE=200809L -o $@ $< $(B)/libinvanim.a $(LDLIBS_ALL)

# Recognition at the paper's scale (issue 5): 30 tea-ceremony grammars, a
# 200-segment lattice with 3 candidates a segment, parsed online through the
# core API (tests/bench_parse.c); instructions under callgrind (skipped
# without valgrind), chart bytes, the winner; then NLTK's InsideChartParser
# and ViterbiParser against invanim on the same grammars and strings
# (skipped without nltk).
bench-parse: $(B)/bench_parse $(B)/bench_parse_float $(B)/invanim
	@sh tests/bench_parse.sh $(B) $(PYTHON)

$(B)/bench_parse: tests/bench_parse.c $(B)/libinvanim.a
	$(CC) $(CFLAGS_ALL) -D_POSIX_C_SOURCE=200809L -o $@ $< $(B)/libinvanim.a $(LDLIBS_ALL)

$(B)/bench_parse_float: tests/bench_parse.c $(B)/libinvanim_float.a
	$(CC) $(CFLAGS_ALL) -D_POSIX_C_SOURCE=200809L -DINVANIM_FLOAT -o $@ $< $(B)/libinvanim_float.a $(LDLIBS_ALL)

# Gesture and motion recognition: the $1 unistroke logs against the plain
# nearest-template baseline, Bandai normal -> active against DTW, unknown
# motions, and the cost of classifying a 200-frame clip (callgrind when
# valgrind is installed); pose clips across four styles, leave one style
# out with the rejection threshold nested (tests/bench_styles.sh); real
# footage, leave one person out (tests/bench_gestures.sh; needs ffmpeg).
# Each part skips without ../shared/data.
bench-recognise: $(B)/invanim $(REC_TOOLS)
	@st=0; sh tests/bench_recognise.sh $(B) || st=1; sh tests/bench_styles.sh $(B) || st=1; \
	  sh tests/bench_gestures.sh $(B) classify || st=1; exit $$st

$(B)/bench_dollar $(B)/dtw_baseline $(B)/bench_classify: $(B)/%: tests/%.c tests/slurp.h $(B)/libinvanim.a
	$(CC) $(CFLAGS_ALL) -g -D_POSIX_C_SOURCE=200809L -o $@ $< $(B)/libinvanim.a $(LDLIBS_ALL)

# Real-device checks (each skipped cleanly without its device): a few
# frames from each /dev/video* through the V4L2 port (tests/devices.sh);
# every /dev/gpiochip* listed read-only, a line driven only when
# IA_TEST_GPIO=CHIP:LINE names one (tests/gpio_devices.sh); 5 frames from
# the first camera libcamera lists.
.PHONY: test-devices test-devices-v4l2 test-devices-gpio
test-devices: test-devices-v4l2 test-devices-gpio test-libcamera-devices
test-devices-v4l2: $(B)/tests/test_v4l2
	@sh tests/devices.sh $(B)
test-devices-gpio: $(B)/gpio_probe
	@sh tests/gpio_devices.sh $(B)

$(B)/gpio_probe: tests/gpio_probe.c $(B)/libinvanim.a
	$(CC) $(CFLAGS_ALL) -D_POSIX_C_SOURCE=200809L -o $@ $< $(B)/libinvanim.a $(LDLIBS_ALL)

# The live pipeline (issue 7): recognition over 12 seeds of the built-in
# motions (actions right and in order, false alarms on other motion,
# latency), frames per second and callgrind instructions per frame at
# 320x240, and a 100,000-frame soak through standard input (no alarm,
# constant memory).
bench-watch: $(B)/invanim $(B)/y4m_loop $(B)/y4m_stream
	@st=0; sh tests/bench_watch.sh $(B) || st=1; sh tests/bench_gestures.sh $(B) watch || st=1; \
	  sh tests/bench_renders.sh $(B) || st=1; exit $$st

$(B)/y4m_loop: tests/y4m_loop.c $(B)/config.flags
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS_ALL) -o $@ $< $(SANFL)

$(B)/y4m_stream: tests/y4m_stream.c $(B)/libinvanim.a
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS_ALL) -D_POSIX_C_SOURCE=200809L -o $@ $< $(B)/libinvanim.a $(LDLIBS_ALL)

# ---- firmware (examples/firmware) ---------------------------------------
# make firmware: the bare-metal Cortex-M4 pipeline (flow, recogniser,
# grammar, alarm pin) on the demo's sequence at 160x120 held in flash;
# prints arm-none-eabi-size and the pipeline's own flash and RAM.
# make firmware-check: the same pipeline on the host, on 32-bit ARM under
# qemu-arm and with the fast watcher, compared byte for byte.  The data
# (rendered clips, a learned model) is made once by FW_INVANIM.  Skipped,
# exit 0, without arm-none-eabi-gcc (check: or qemu-arm).
FW_OUT     ?= $(B)/firmware
FW_INVANIM ?= $(B)/invanim
.PHONY: firmware firmware-check firmware-run
firmware: $(B)/invanim $(B)/libinvanim.a
	@sh examples/firmware/fw.sh build "$(FW_OUT)" "$(FW_INVANIM)" "$(CC)" "$(ARM_CC)" "$(ARM_SIZE)" "$(QEMU_ARM)" "$(B)/libinvanim.a"

firmware-check: $(B)/invanim $(B)/libinvanim.a
	@sh examples/firmware/fw.sh check "$(FW_OUT)" "$(FW_INVANIM)" "$(CC)" "$(ARM_CC)" "$(ARM_SIZE)" "$(QEMU_ARM)" "$(B)/libinvanim.a"

# make firmware-run: the bare-metal firmware itself booted on QEMU's
# mps2-an386 (Cortex-M4; qemu-system-arm, semihosting, -icount): its output
# equal to the host's, its stack within fw.ld's, instructions per frame.
firmware-run: $(B)/invanim $(B)/libinvanim.a
	@sh examples/firmware/fw.sh run "$(FW_OUT)" "$(FW_INVANIM)" "$(CC)" "$(ARM_CC)" "$(ARM_SIZE)" "$(QEMU_ARM)" "$(B)/libinvanim.a"

# ---- cross builds -------------------------------------------------------
ARM_CC    ?= arm-none-eabi-gcc
ARM_SIZE  ?= arm-none-eabi-size
ARM_NM    ?= arm-none-eabi-nm
QEMU_ARM  ?= qemu-arm

# Fixed core for Cortex-M0/M4 (-Werror, no heap/stdio/libm/float helpers),
# the LK code size against its 8 KB budget, and the unit tests on 32-bit ARM
# (newlib rdimon under qemu-arm; the host float build writes the oracle).
# Skipped, exit 0, when the ARM toolchain or qemu-arm is missing.
cross:
	@sh tests/cross.sh "$(ARM_CC)" "$(ARM_SIZE)" "$(ARM_NM)" "$(QEMU_ARM)" "$(TEST_NAMES)" "$(B)" "$(MAKE)"

# ---- install ------------------------------------------------------------
# PREFIX/include/invanim.h, the port headers in PREFIX/include/invanim/
# (invanim.pc's Cflags put both on the path), PREFIX/lib/libinvanim.a (core
# and ports), PREFIX/lib/pkgconfig/invanim.pc and the CLI PREFIX/bin/invanim.
# DESTDIR is honoured; the .pc file names PREFIX.
VERSION := $(shell sed -n 's/^.define INVANIM_VERSION_STRING "\(.*\)"/\1/p' invanim.h)

install: $(B)/libinvanim.a $(B)/invanim
	@test -n "$(VERSION)" || { echo "install: no INVANIM_VERSION_STRING in invanim.h"; exit 1; }
	install -d '$(DESTDIR)$(PREFIX)/include/invanim' '$(DESTDIR)$(PREFIX)/lib/pkgconfig' '$(DESTDIR)$(PREFIX)/bin'
	install -m 644 invanim.h '$(DESTDIR)$(PREFIX)/include/'
	for h in $(PORT_HDR); do install -m 644 $$h '$(DESTDIR)$(PREFIX)/include/invanim/' || exit 1; done
	install -m 644 $(B)/libinvanim.a '$(DESTDIR)$(PREFIX)/lib/'
	install -m 755 $(B)/invanim '$(DESTDIR)$(PREFIX)/bin/'
	sed -e 's|@PREFIX@|$(PREFIX)|g' -e 's|@VERSION@|$(VERSION)|g' \
	  -e 's|@REQUIRES_PRIVATE@|$(PC_REQUIRES_PRIVATE)|g' -e 's|@LIBS_PRIVATE@|$(PC_LIBS_PRIVATE)|g' invanim.pc.in > $(B)/invanim.pc
	install -m 644 $(B)/invanim.pc '$(DESTDIR)$(PREFIX)/lib/pkgconfig/'

clean:
	rm -rf build

# ---- the studio: the core in a web page ------------------------------------
# make studio: build/studio/{index.html, studio.js, shots.js, invanim.wasm},
# invanim.c compiled by clang --target=wasm32 and wasm-ld (no Emscripten;
# skipped with a message without them).  Serve it: python3 -m http.server -d
# build/studio.
# make test-studio: the JS API under node against the CLI byte for byte (fk
# of every BVH in ../shared/data/mocap, rendered frames, fits, tracks, the
# shot assessment of tests/previs); skipped without node; the page in
# headless Chromium when chromium is installed.
WASM_CC ?= clang
WASM_LD ?= wasm-ld
.PHONY: studio test-studio
studio:
	@sh examples/studio/build.sh $(B)/studio "$(WASM_CC)" "$(WASM_LD)"

test-studio: studio $(B)/invanim
	@sh tests/studio_test.sh $(B)

# make bench-studio: make test-studio with its wall-clock targets asserted
# (page load to first frame under 1 s, a drag move re-fitted and redrawn
# within 16 ms); make test-studio only reports them.
.PHONY: bench-studio
bench-studio: studio $(B)/invanim
	@IA_STUDIO_TIMING=1 sh tests/studio_test.sh $(B)
