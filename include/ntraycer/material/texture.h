#pragma once
/// Colour textures: linear RGB texels with glTF-style wrap modes and bilinear filtering.
/// Texture coordinates follow glTF: (0,0) is the top-left corner of the image, v grows downward.
#include <string>
#include <vector>

#include "ntraycer/core/math.h"

namespace ntraycer {

/// How coordinates outside [0,1] are mapped.
enum class Wrap { Repeat, Clamp, Mirror };

/// An RGB image texture, already decoded to linear values.
struct Texture {
    std::string name;            ///< where it came from, for reports
    int width = 0, height = 0;   ///< size in texels
    std::vector<Color> texels;   ///< row-major from the top
    Wrap wrap_s = Wrap::Repeat;  ///< wrap mode along u
    Wrap wrap_t = Wrap::Repeat;  ///< wrap mode along v
    Color mean{1.f};             ///< average texel, used where a single value is needed

    /// Bilinearly filtered value at texture coordinates uv.
    Color lookup(Vec2 uv) const;
    /// Recomputes `mean` from the texels.
    void update_mean();
};

/// Decodes 8-bit sRGB to linear (exact sRGB transfer curve).
float srgb_to_linear(float encoded);

/// Texture from interleaved 8-bit pixels with `channels` channels (1..4; alpha ignored);
/// `srgb` decodes the sRGB curve (colour textures), otherwise values are taken as linear.
Texture texture_from_8bit(const unsigned char* pixels, int width, int height, int channels,
                          bool srgb, std::string name);

}  // namespace ntraycer
