// REVREPLAY_HOT marks the functions that set the cost of a run (the network's right-hand side,
// CVODE's vector operations and corrector). In the portable build (the default: baseline
// x86-64, so that a binary runs on every x86-64 machine) GCC compiles each of them twice, for
// baseline x86-64 and for x86-64-v3 (AVX2), and the loader picks the one the CPU supports
// (target_clones, an ifunc). The clones give the same bits: the build does not contract a*b + c
// into fused multiply-adds (-ffp-contract=off) and every sum has a fixed association
// (common/reduce.hpp), so only the width of the vector registers differs. With
// REVREPLAY_NATIVE=ON the whole build already targets this CPU and the attribute is empty.
#pragma once

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && !defined(REVREPLAY_NATIVE_BUILD)
#define REVREPLAY_HOT __attribute__((target_clones("default", "arch=x86-64-v3")))
#else
#define REVREPLAY_HOT
#endif
