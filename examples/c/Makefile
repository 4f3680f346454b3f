# Build the C replay program against the aerman static library.
#
#   cargo build --release -p aerman-ffi     # target/release/libaerman_ffi.a
#   make -C examples/c                       # target/c/aerman_replay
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

.PHONY: clean
clean:
	rm -f $(OUT)/aerman_replay
