#pragma once
/// Tangents for normal maps where a file has none: MikkTSpace's construction (Mikkelsen 2008),
/// which glTF requires a renderer to use when TANGENT is absent.
#include "ntraycer/scene/scene_desc.h"

namespace ntraycer {

/// Fills m.tangents from m.positions, m.normals and the texture coordinates of set `texcoord`
/// (0: m.uvs, 1: m.uvs1). Per triangle the tangent is dp/du and the bitangent's direction
/// dp/dv; at each vertex the triangles' tangents, projected onto the plane of the vertex normal,
/// are summed weighted by the triangle's angle there, separately for the triangles of each
/// handedness (mirrored texture coordinates: a vertex shared by both gets a copy, so m may
/// gain vertices, and its indices are rewritten to them). The sign w makes the bitangent
/// cross(normal, tangent) * w point up the texture image (towards smaller v, as glTF's normal
/// maps expect). A vertex whose triangles give no usable tangent gets one perpendicular to its
/// normal.
void generate_tangents(MeshData& m, int texcoord);

}  // namespace ntraycer
