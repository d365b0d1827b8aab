#include "ntraycer/material/texture.h"

#include <algorithm>
#include <cmath>

#include "ntraycer/core/error.h"

namespace ntraycer {

float srgb_to_linear(float v) {
    return v <= 0.04045f ? v / 12.92f : std::pow((v + 0.055f) / 1.055f, 2.4f);
}

namespace {

int wrap_index(int i, int n, Wrap w) {
    switch (w) {
        case Wrap::Clamp:
            return std::clamp(i, 0, n - 1);
        case Wrap::Mirror: {
            int period = 2 * n;
            int m = ((i % period) + period) % period;
            return m < n ? m : period - 1 - m;
        }
        default:
            return ((i % n) + n) % n;
    }
}

}  // namespace

Color Texture::lookup(Vec2 uv) const {
    if (width <= 0 || height <= 0) return Color(1.f);
    // Texel centres sit at half-integer coordinates.
    float x = uv.x * float(width) - 0.5f, y = uv.y * float(height) - 0.5f;
    if (!std::isfinite(x) || !std::isfinite(y)) return mean;
    float fx = std::floor(x), fy = std::floor(y);
    // Keep the integer part in range before converting (huge uvs would overflow int).
    fx = std::fmod(fx, float(2 * width));
    fy = std::fmod(fy, float(2 * height));
    int x0 = int(fx), y0 = int(fy);
    float tx = x - std::floor(x), ty = y - std::floor(y);
    auto at = [&](int xi, int yi) {
        return texels[size_t(wrap_index(yi, height, wrap_t)) * size_t(width) +
                      size_t(wrap_index(xi, width, wrap_s))];
    };
    return (1.f - ty) * ((1.f - tx) * at(x0, y0) + tx * at(x0 + 1, y0)) +
           ty * ((1.f - tx) * at(x0, y0 + 1) + tx * at(x0 + 1, y0 + 1));
}

void Texture::update_mean() {
    double s[3] = {0, 0, 0};
    for (const Color& c : texels)
        for (int k = 0; k < 3; ++k) s[k] += c[k];
    double n = texels.empty() ? 1.0 : double(texels.size());
    mean = texels.empty() ? Color(1.f) : Color(float(s[0] / n), float(s[1] / n), float(s[2] / n));
}

Texture texture_from_8bit(const unsigned char* px, int width, int height, int channels, bool srgb,
                          std::string name) {
    NT_CHECK(width > 0 && height > 0 && channels >= 1 && channels <= 4);
    Texture t;
    t.name = std::move(name);
    t.width = width;
    t.height = height;
    t.texels.resize(size_t(width) * size_t(height));
    float lut[256];
    for (int i = 0; i < 256; ++i)
        lut[i] = srgb ? srgb_to_linear(float(i) / 255.f) : float(i) / 255.f;
    for (size_t i = 0; i < t.texels.size(); ++i) {
        const unsigned char* p = px + i * size_t(channels);
        t.texels[i] = channels >= 3 ? Color(lut[p[0]], lut[p[1]], lut[p[2]]) : Color(lut[p[0]]);
    }
    t.update_mean();
    return t;
}

}  // namespace ntraycer
