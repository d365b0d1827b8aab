#pragma once
/// Texture files: an image file decoded through the image module into a Texture.
#include <string>

#include "ntraycer/material/texture.h"

namespace ntraycer {

/// Loads an image file through OpenImageIO (the image module); `srgb` decodes 8-bit values with
/// the sRGB curve (colour textures). Throws IoError naming the file.
Texture load_texture_file(const std::string& path, bool srgb);

}  // namespace ntraycer
