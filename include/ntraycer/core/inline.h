#pragma once
/// Forced inlining and per-function instruction sets, spelled one way everywhere. The GNU
/// attribute form fits both a function declaration (before it) and a lambda (after its
/// parameter list).

/// Inline this function or lambda into every caller (hot paths whose callers are compiled for
/// another instruction set, or that the compiler's size limits would leave out of line).
#define NT_ALWAYS_INLINE __attribute__((always_inline))
/// Compile this function or lambda for AVX2 (no FMA: the same IEEE operations as the baseline).
#define NT_TARGET_AVX2 __attribute__((target("avx2")))
