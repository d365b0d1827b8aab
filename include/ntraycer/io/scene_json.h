#pragma once
/// Scene file (JSON, format version 1) -> SceneDesc. All problems of a file are collected and
/// thrown at once as a SceneError, each with file:line:col, JSON pointer and what was expected.
#include <string>

#include "ntraycer/scene/scene_desc.h"

namespace ntraycer {

/// Reads and parses a scene file; referenced model files are not loaded yet. Throws SceneError.
SceneDesc parse_scene_file(const std::string& path);
/// Parses scene text; `file` names it in messages. Throws SceneError.
SceneDesc parse_scene(const std::string& text, const std::string& file);

/// FNV-1a 64-bit hash of bytes (used to identify scene contents in image metadata).
uint64_t fnv1a64(const std::string& bytes);

}  // namespace ntraycer
