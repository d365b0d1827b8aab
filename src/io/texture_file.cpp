#include "ntraycer/io/texture_file.h"

#include <algorithm>

#include "ntraycer/core/error.h"
#include "ntraycer/io/image_module.h"
#include "ntraycer/io/input_file.h"

namespace ntraycer {

Texture load_texture_file(const std::string& path, bool srgb) {
    check_input_file(path, "texture");
    ImageData img;
    std::string err = image_module(path).read(path, true, double(1 << 28), img);
    if (!err.empty()) throw IoError(path + ": cannot read texture: " + err);
    if (img.width > 65536 || img.height > 65536 || img.depth != 1)
        throw IoError(path + ": unsupported texture size " + std::to_string(img.width) + "x" +
                      std::to_string(img.height));
    const int nc = img.channels;  // the stride; at most the first 4 channels are used
    if (nc < 1) throw IoError(path + ": the image has no channels");
    if (img.uint8)
        return texture_from_8bit(img.u8.data(), img.width, img.height, std::min(nc, 4), srgb, path);
    // Floating-point (or 16-bit) pixels: an sRGB-encoded file's colour channels are decoded.
    const int keep = std::min(nc, 4), colour = keep >= 3 ? 3 : 1;
    std::vector<float> px(size_t(img.width) * img.height * size_t(keep));
    for (size_t i = 0; i < size_t(img.width) * img.height; ++i)
        for (int k = 0; k < keep; ++k) {
            const float v = img.f32[i * size_t(nc) + size_t(k)];
            px[i * size_t(keep) + size_t(k)] =
                (srgb && !img.file_float && k < colour) ? srgb_to_linear(v) : v;
        }
    Texture t = texture_from_float(px.data(), img.width, img.height, keep, path);
    return t;
}

}  // namespace ntraycer
