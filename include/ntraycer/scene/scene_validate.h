#pragma once
/// The validate stage, between load and flatten: a loaded SceneDesc is checked as a whole, so
/// that flattening may trust every index, count and number in it. Problems are collected and
/// reported at once.
#include "ntraycer/scene/scene_desc.h"

namespace ntraycer {

/// Throws SceneError listing every problem of a loaded scene: no geometry, no camera, a
/// material or texture index out of range, a mesh whose indices, normals or texture
/// coordinates do not match its positions, a non-finite position, a sphere radius that is not
/// positive and finite.
void validate_scene(const SceneDesc& desc);

}  // namespace ntraycer
