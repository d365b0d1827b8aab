#pragma once
/// Triangulation of the polygons model files hold (OBJ faces of any size).
#include <cstdint>
#include <vector>

#include "ntraycer/core/math.h"

namespace ntraycer {

/// At most this many vertices are ear-clipped; a larger polygon that is not convex is fanned.
inline constexpr size_t kMaxEarClipVertices = 4096;

/// Triangulates the polygon p (3D, about planar, vertices in order), appending index triples
/// into p to `out` that keep the polygon's winding. A convex polygon is fanned from vertex 0;
/// another is ear-clipped in the plane of its Newell normal. Returns false where no ear could
/// be found (a self-intersecting or degenerate polygon) or the polygon is too large to clip:
/// the rest of it was then fanned.
bool triangulate_polygon(const std::vector<Vec3>& p, std::vector<uint32_t>& out);

}  // namespace ntraycer
