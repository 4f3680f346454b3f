# Build the C replay program against the aerman static library.
#
#   cargo build --release -p aerman-ffi     # target/release/libaerman_ffi.a
#   make -C examples/c                       # target/c/aerman_replay
#
# Single precision (include/aerman_f32.h; its own target directory so that
# the f64 library stays):
#   cargo build --release -p aerman-ffi --features f32 --target-dir target/f32
#   make -C examples/c f32                   # target/c/aerman_replay_f32
#
# Only the system C compiler and the static library are needed: the library
# is no_std (no allocator, no unwinder); it references memcpy/memset/memcmp
# /bcmp and fmod, which libc and libm provide.

ROOT    := $(abspath $(dir $(lastword $(MAKEFILE_LIST)))/../..)
CC      ?= cc
CFLAGS  ?= -std=c11 -O2 -Wall -Wextra -Wpedantic -Werror
LIB     ?= $(ROOT)/target/release/libaerman_ffi.a
OUT     ?= $(ROOT)/target/c

$(OUT)/aerman_replay: aerman_replay.c $(ROOT)/include/aerman.h $(LIB)
	mkdir -p $(OUT)
	$(CC) $(CFLAGS) -I$(ROOT)/include -o $@ aerman_replay.c $(LIB) -lm -Wl,--gc-sections

LIB_F32 ?= $(ROOT)/target/f32/release/libaerman_ffi.a

.PHONY: f32
f32: $(OUT)/aerman_replay_f32

$(OUT)/aerman_replay_f32: aerman_replay.c $(ROOT)/include/aerman_f32.h $(LIB_F32)
	mkdir -p $(OUT)
	$(CC) $(CFLAGS) -DAERMAN_F32 -I$(ROOT)/include -o $@ aerman_replay.c $(LIB_F32) -lm -Wl,--gc-sections

.PHONY: clean
clean:
	rm -f $(OUT)/aerman_replay $(OUT)/aerman_replay_f32
