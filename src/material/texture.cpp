#include "ntraycer/material/texture.h"

#include <algorithm>
#include <cmath>

#include "ntraycer/core/error.h"

namespace ntraycer {

float srgb_to_linear(float v) {
    return v <= 0.04045f ? v / 12.92f : std::pow((v + 0.055f) / 1.055f, 2.4f);
}

namespace {

/// 8-bit value -> linear, for sRGB-encoded and for linear bytes.
struct ByteTables {
    float srgb[256], linear[256];
    ByteTables() {
        for (int i = 0; i < 256; ++i) {
            srgb[i] = srgb_to_linear(float(i) / 255.f);
            linear[i] = float(i) / 255.f;
        }
    }
};
const ByteTables& byte_tables() {
    static const ByteTables t;
    return t;
}

/// Linear -> sRGB byte, for storing the mips of sRGB textures.
unsigned char linear_to_srgb_byte(float v) {
    v = std::clamp(v, 0.f, 1.f);
    const float e = v <= 0.0031308f ? 12.92f * v : 1.055f * std::pow(v, 1.f / 2.4f) - 0.055f;
    return (unsigned char)std::lround(e * 255.f);
}

int wrap_index(int i, int n, Wrap w) {
    switch (w) {
        case Wrap::Clamp:
            return std::clamp(i, 0, n - 1);
        case Wrap::Mirror: {
            int period = 2 * n;
            int m = ((i % period) + period) % period;
            return m < n ? m : period - 1 - m;
        }
        case Wrap::Repeat:
            return ((i % n) + n) % n;
    }
    NT_UNREACHABLE();
}

}  // namespace

Vec4 Texture::texel(int level, int x, int y) const {
    const Level& l = levels[size_t(level)];
    const size_t i = l.offset + size_t(wrap_index(y, l.height, wrap_t)) * size_t(l.width) +
                     size_t(wrap_index(x, l.width, wrap_s));
    if (!texels8.empty()) {
        const unsigned char* p = texels8.data() + 4 * i;
        const ByteTables& t = byte_tables();
        const float* c = srgb ? t.srgb : t.linear;
        return Vec4(c[p[0]], c[p[1]], c[p[2]], t.linear[p[3]]);
    }
    const float* p = texelsf.data() + 4 * i;
    return Vec4(p[0], p[1], p[2], p[3]);
}

Vec4 Texture::lookup(Vec2 uv, float lod) const {
    if (levels.empty()) return Vec4(1.f);
    auto sample_level = [&](int level) {
        const Level& l = levels[size_t(level)];
        // Texel centres sit at half-integer coordinates.
        float x = uv.x * float(l.width) - 0.5f, y = uv.y * float(l.height) - 0.5f;
        if (!std::isfinite(x) || !std::isfinite(y)) return mean;
        float fx = std::floor(x), fy = std::floor(y);
        const float tx = x - fx, ty = y - fy;
        // Keep the integer part in range before converting (huge uvs would overflow int): a
        // clamped axis to just outside the texture, the others modulo a whole period of their
        // wrap (two widths, which mirroring needs).
        auto in_range = [](float f, int n, Wrap w) {
            return w == Wrap::Clamp ? std::clamp(f, -1.f, float(n)) : std::fmod(f, float(2 * n));
        };
        fx = in_range(fx, l.width, wrap_s);
        fy = in_range(fy, l.height, wrap_t);
        const int x0 = int(fx), y0 = int(fy);
        if (nearest && level == 0)
            return texel(level, tx < 0.5f ? x0 : x0 + 1, ty < 0.5f ? y0 : y0 + 1);
        return (1.f - ty) * ((1.f - tx) * texel(level, x0, y0) + tx * texel(level, x0 + 1, y0)) +
               ty * ((1.f - tx) * texel(level, x0, y0 + 1) + tx * texel(level, x0 + 1, y0 + 1));
    };
    if (!mipmaps || !(lod > 0.f) || levels.size() == 1) return sample_level(0);
    const float top = float(levels.size() - 1);
    if (lod >= top) return sample_level(int(top));
    const int l0 = int(lod);
    const float t = lod - float(l0);
    return (1.f - t) * sample_level(l0) + t * sample_level(l0 + 1);
}

void Texture::finish() {
    NT_CHECK(width > 0 && height > 0 &&
             (texels8.size() == 4 * size_t(width) * height ||
              texelsf.size() == 4 * size_t(width) * height));
    levels.assign(1, Level{width, height, 0});
    // Each level: the box filter of the one before, in linear values: 2 x 2 texels, and where
    // the level before has an odd size, its last column or row goes into the last texel (2 or 3
    // texels wide there), so that no texel is dropped.
    while (levels.back().width > 1 || levels.back().height > 1) {
        const Level prev = levels.back();
        Level next{std::max(1, prev.width / 2), std::max(1, prev.height / 2), 0};
        const size_t prev_count = size_t(prev.width) * prev.height;
        next.offset = prev.offset + prev_count;
        const size_t count = size_t(next.width) * next.height;
        const bool bytes = !texels8.empty();
        if (bytes)
            texels8.resize(4 * (next.offset + count));
        else
            texelsf.resize(4 * (next.offset + count));
        for (int y = 0; y < next.height; ++y)
            for (int x = 0; x < next.width; ++x) {
                Vec4 sum(0.f);
                int n = 0;
                const int x1 = x + 1 == next.width ? prev.width : 2 * x + 2;
                const int y1 = y + 1 == next.height ? prev.height : 2 * y + 2;
                for (int sy = 2 * y; sy < y1; ++sy)
                    for (int sx = 2 * x; sx < x1; ++sx) {
                        const size_t i = prev.offset + size_t(sy) * prev.width + size_t(sx);
                        if (bytes) {
                            const unsigned char* p = texels8.data() + 4 * i;
                            const ByteTables& t = byte_tables();
                            const float* c = srgb ? t.srgb : t.linear;
                            sum += Vec4(c[p[0]], c[p[1]], c[p[2]], t.linear[p[3]]);
                        } else {
                            const float* p = texelsf.data() + 4 * i;
                            sum += Vec4(p[0], p[1], p[2], p[3]);
                        }
                        ++n;
                    }
                const Vec4 v = sum / float(n);
                const size_t o = 4 * (next.offset + size_t(y) * next.width + size_t(x));
                if (bytes) {
                    for (int k = 0; k < 3; ++k)
                        texels8[o + k] =
                            srgb ? linear_to_srgb_byte(v[k])
                                 : (unsigned char)std::lround(std::clamp(v[k], 0.f, 1.f) * 255.f);
                    texels8[o + 3] = (unsigned char)std::lround(std::clamp(v[3], 0.f, 1.f) * 255.f);
                } else {
                    for (int k = 0; k < 4; ++k) texelsf[o + k] = v[k];
                }
            }
        levels.push_back(next);
    }
    // The mean of level 0, in linear values.
    double s[4] = {0, 0, 0, 0};
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x) {
            const Vec4 v = texel(0, x, y);
            for (int k = 0; k < 4; ++k) s[k] += v[k];
        }
    const double n = double(width) * height;
    mean = Vec4(float(s[0] / n), float(s[1] / n), float(s[2] / n), float(s[3] / n));
}

Texture texture_from_8bit(const unsigned char* px, int width, int height, int channels, bool srgb,
                          std::string name) {
    NT_CHECK(width > 0 && height > 0 && channels >= 1 && channels <= 4);
    Texture t;
    t.name = std::move(name);
    t.width = width;
    t.height = height;
    t.srgb = srgb;
    t.has_alpha = channels == 2 || channels == 4;
    const size_t n = size_t(width) * size_t(height);
    t.texels8.resize(4 * n);
    for (size_t i = 0; i < n; ++i) {
        const unsigned char* p = px + i * size_t(channels);
        unsigned char* o = t.texels8.data() + 4 * i;
        o[0] = p[0];
        o[1] = channels >= 3 ? p[1] : p[0];
        o[2] = channels >= 3 ? p[2] : p[0];
        o[3] = channels == 4 ? p[3] : channels == 2 ? p[1] : 255;
    }
    t.finish();
    return t;
}

Texture texture_from_float(const float* px, int width, int height, int channels, std::string name) {
    NT_CHECK(width > 0 && height > 0 && channels >= 1 && channels <= 4);
    Texture t;
    t.name = std::move(name);
    t.has_alpha = channels == 2 || channels == 4;
    t.width = width;
    t.height = height;
    const size_t n = size_t(width) * size_t(height);
    t.texelsf.resize(4 * n);
    for (size_t i = 0; i < n; ++i) {
        const float* p = px + i * size_t(channels);
        float* o = t.texelsf.data() + 4 * i;
        o[0] = p[0];
        o[1] = channels >= 3 ? p[1] : p[0];
        o[2] = channels >= 3 ? p[2] : p[0];
        o[3] = channels == 4 ? p[3] : channels == 2 ? p[1] : 1.f;
    }
    t.finish();
    return t;
}

}  // namespace ntraycer
