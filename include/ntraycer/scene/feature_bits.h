#pragma once
/// Feature bits a render kernel can be specialised on (see scene/features.h for the analysis).
#include <cstdint>

namespace ntraycer::feature {
inline constexpr uint32_t kTriangles = 1u;  ///< triangle intersection
inline constexpr uint32_t kQuads = 2u;      ///< quad intersection
inline constexpr uint32_t kSpheres = 4u;    ///< sphere intersection
inline constexpr uint32_t kPrims = 7u;      ///< all primitive kinds
inline constexpr uint32_t kLights = 8u;     ///< light sampling (NEE) code
inline constexpr uint32_t kTextures = 16u;  ///< texture lookups
inline constexpr uint32_t kAll = 31u;       ///< the generic kernel
}  // namespace ntraycer::feature
