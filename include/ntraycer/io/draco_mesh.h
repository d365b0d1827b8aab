#pragma once
/// KHR_draco_mesh_compression: a glTF primitive's Draco-compressed bufferView decoded (through
/// Debian's libdraco) into the vertex attributes and triangle indices that the accessors would
/// otherwise hold.
#include <map>
#include <string>

#include "ntraycer/scene/scene_desc.h"

namespace ntraycer {

/// Decodes `size` bytes of Draco mesh data. `attributes` maps glTF attribute names (POSITION,
/// NORMAL, TEXCOORD_0, TEXCOORD_1, TANGENT, COLOR_0) to the Draco attribute ids of the
/// extension object; other names are ignored. Fills positions, normals, uvs, uvs1, tangents,
/// colors and indices of `out` (3 per triangle, each < positions.size()). Returns "" or what
/// is wrong (undecodable data, a missing or mis-sized attribute, non-finite values, more than
/// `max_bytes` decoded).
std::string decode_draco_mesh(const unsigned char* data, size_t size,
                              const std::map<std::string, int>& attributes, double max_bytes,
                              MeshData& out);

}  // namespace ntraycer
