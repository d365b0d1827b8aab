#include "ntraycer/io/texture_file.h"

#include <algorithm>

#include "ntraycer/core/error.h"
#include "ntraycer/io/image_module.h"

namespace ntraycer {

Texture load_texture_file(const std::string& path, bool srgb) {
    ImageData img;
    std::string err = image_module(path).read(path, true, double(1 << 28), img);
    if (!err.empty()) throw IoError(path + ": cannot read texture: " + err);
    if (img.width > 65536 || img.height > 65536 || img.depth != 1)
        throw IoError(path + ": unsupported texture size " + std::to_string(img.width) + "x" +
                      std::to_string(img.height));
    const int nc = img.channels;  // the stride; at most the first 3 channels are used
    Texture t;
    if (img.uint8) {
        t = texture_from_8bit(img.u8.data(), img.width, img.height, nc, srgb, path);
    } else {
        t.name = path;
        t.width = img.width;
        t.height = img.height;
        t.texels.resize(size_t(img.width) * img.height);
        for (size_t i = 0; i < t.texels.size(); ++i) {
            for (int k = 0; k < 3; ++k) {
                float v = img.f32[i * nc + std::min(k, nc - 1)];
                t.texels[i][k] = (srgb && !img.file_float) ? srgb_to_linear(v) : v;
            }
        }
        t.update_mean();
    }
    return t;
}

}  // namespace ntraycer
