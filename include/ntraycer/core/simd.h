#pragma once
/// Instruction-set tags. Traversal compiled for an instruction set passes its tag to a leaf
/// callback that takes one (Bvh::traverse), so the leaf tests its primitives with that set's
/// code: with SimdAvx2, the callback's code may call functions compiled for AVX2 (the
/// traversal is flattened, so they are inlined into it).
namespace ntraycer {

struct SimdSse {};   ///< the baseline, x86-64-v2 (SSE4.2)
struct SimdAvx2 {};  ///< AVX2 (no FMA: the same IEEE operations as the baseline)

}  // namespace ntraycer
