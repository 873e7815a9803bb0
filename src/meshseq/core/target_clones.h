// Function multiversioning for the few loops that decide decoding speed.
//
// MESHSEQ_HOT_CLONES on a function compiles it twice, for x86-64-v3 (AVX2,
// BMI2, LZCNT: every x86-64 CPU since 2013-2015) and for the baseline, and
// the dynamic loader picks one for the CPU it runs on (an ifunc). Everything
// the function inlines (the range decoder, the models' updates) is compiled
// for that target too: the cdf update becomes one 256-bit step instead of two
// 128-bit ones, the renormalisation a single lzcnt (docs/DECISIONS.md
// "Decoder speed" says what it gains, and why the default profile's spatial
// decoder is not cloned). The two versions compute the same integers, and
// the same floats in the same order (no contraction into fused
// multiply-adds: -ffp-contract=off), so files and decodes do not depend on
// the CPU; the tests run whichever the machine picks.
//
// Only on x86-64 Linux with GCC or Clang (ifuncs need the GNU dynamic
// loader); elsewhere (WASM, other systems) the macro is empty. Defining
// MESHSEQ_NO_CLONES (-DMESHSEQ_NO_CLONES) builds the baseline versions only,
// to test them on a machine that would pick the AVX2 ones.
#pragma once

#if defined(__x86_64__) && defined(__linux__) && !defined(__EMSCRIPTEN__) && defined(__has_attribute) && \
    !defined(MESHSEQ_NO_CLONES)
#if __has_attribute(target_clones)
#define MESHSEQ_HOT_CLONES __attribute__((target_clones("arch=x86-64-v3", "default")))
#endif
#endif
#ifndef MESHSEQ_HOT_CLONES
#define MESHSEQ_HOT_CLONES
#endif
