#pragma once
/// Texture files: an image file decoded through the image module into a Texture.
#include <string>

#include "ntraycer/material/texture.h"

namespace ntraycer {

/// The most values (texels x channels) a texture may decode to: 2^28, 1 GiB as 8-bit RGBA.
inline constexpr double kMaxTextureValues = double(1 << 28);

/// The width and height a PNG or JPEG file's header states, read from its first bytes without
/// decoding; false if the bytes are neither or the header is cut short.
bool image_header_size(const unsigned char* bytes, size_t size, int& width, int& height);

/// Why an encoded image (PNG or JPEG bytes, as glTF embeds them) must not be decoded, or "" if
/// it may: not PNG or JPEG, or a header that claims more than kMaxTextureValues RGBA values or
/// more than max_bytes of memory.
std::string refuse_encoded_image(const unsigned char* bytes, size_t size, double max_bytes);

/// Loads an image file through OpenImageIO (the image module); `srgb` decodes 8-bit values with
/// the sRGB curve (colour textures). Throws IoError naming the file.
Texture load_texture_file(const std::string& path, bool srgb);

}  // namespace ntraycer
