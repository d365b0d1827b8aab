#pragma once
/// Image textures: RGBA texels with a mip pyramid, glTF wrap modes and filters, looked up at a
/// level of detail that the ray's footprint decides. 8-bit images keep their bytes (4 per
/// texel) and decode the sRGB curve of colour textures at each lookup (a 256-entry table), so
/// a 4096 x 4096 texture takes 85 MiB with its mips; floating-point images keep floats.
/// Texture coordinates follow glTF: (0,0) is the top-left corner of the image, v grows downward.
#include <string>
#include <vector>

#include "ntraycer/core/math.h"

namespace ntraycer {

/// How coordinates outside [0,1] are mapped.
enum class Wrap { Repeat, Clamp, Mirror };

/// An RGBA image texture.
struct Texture {
    std::string name;            ///< where it came from, for reports
    int width = 0, height = 0;   ///< size in texels of level 0
    bool srgb = false;           ///< 8-bit rgb holds sRGB-encoded values (alpha is always linear)
    bool has_alpha = false;      ///< the image has an alpha channel (else alpha is 1)
    bool nearest = false;        ///< magnification picks the nearest texel (glTF NEAREST)
    bool mipmaps = true;         ///< minification uses the mip pyramid (glTF *_MIPMAP_* or unset)
    Wrap wrap_s = Wrap::Repeat;  ///< wrap mode along u
    Wrap wrap_t = Wrap::Repeat;  ///< wrap mode along v
    Vec4 mean{1.f};              ///< average texel (linear), where a single value is needed

    /// One level of the pyramid: its size and where its texels start.
    struct Level {
        int width = 0, height = 0;
        size_t offset = 0;  ///< first texel (4 values each) in texels8 or texelsf
    };
    std::vector<Level> levels;           ///< level 0 first, each half the size of the one before
    std::vector<unsigned char> texels8;  ///< RGBA8, rows from the top (8-bit textures)
    std::vector<float> texelsf;          ///< RGBA32F, rows from the top (floating-point textures)

    /// The filtered value at texture coordinates uv: bilinear (or nearest) within a level, and
    /// between the two levels around `lod` (log2 of the footprint in level-0 texels; 0 or less
    /// is level 0).
    Vec4 lookup(Vec2 uv, float lod = 0.f) const;
    /// Level 0's texel (x, y) in linear values, wrapping as the texture does.
    Vec4 texel(int level, int x, int y) const;
    /// Builds the mip pyramid from level 0 (box filter in linear values) and the mean.
    void finish();
    /// Bytes held by the texels of every level.
    size_t memory_bytes() const { return texels8.size() + texelsf.size() * sizeof(float); }
};

/// Decodes 8-bit sRGB to linear (exact sRGB transfer curve).
float srgb_to_linear(float encoded);

/// Texture from interleaved 8-bit pixels with `channels` channels (1 grey, 2 grey + alpha,
/// 3 RGB, 4 RGBA); `srgb` marks the colour channels as sRGB-encoded (colour textures), else
/// they are linear (data such as roughness or normals). Builds the mips.
Texture texture_from_8bit(const unsigned char* pixels, int width, int height, int channels,
                          bool srgb, std::string name);
/// Texture from interleaved linear floats with `channels` channels (as above).
Texture texture_from_float(const float* pixels, int width, int height, int channels,
                           std::string name);

}  // namespace ntraycer
