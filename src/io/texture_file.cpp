#include "ntraycer/io/texture_file.h"

#include <algorithm>
#include <cstdint>

#include "ntraycer/core/error.h"
#include "ntraycer/io/image_module.h"
#include "ntraycer/io/input_file.h"

namespace ntraycer {

bool image_header_size(const unsigned char* b, size_t n, int& width, int& height) {
    auto be32 = [&](size_t i) {
        return uint32_t(b[i]) << 24 | uint32_t(b[i + 1]) << 16 | uint32_t(b[i + 2]) << 8 | b[i + 3];
    };
    static const unsigned char kPng[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
    if (n >= 24 && std::equal(kPng, kPng + 8, b) && std::equal(b + 12, b + 16, "IHDR")) {
        const uint32_t w = be32(16), h = be32(20);  // at most 2^31 - 1 by the PNG standard
        if (w > 0x7FFFFFFFu || h > 0x7FFFFFFFu) return false;
        width = int(w);
        height = int(h);
        return true;
    }
    if (n < 4 || b[0] != 0xFF || b[1] != 0xD8) return false;
    // JPEG: markers FF xx with a 16-bit length each, up to a start-of-frame (C0-CF except the
    // C4 Huffman table, C8 reserved and CC arithmetic conditioning), which holds the size.
    size_t i = 2;
    while (i + 4 <= n) {
        if (b[i] != 0xFF) return false;
        const unsigned char m = b[i + 1];
        if (m == 0xFF) {  // fill byte
            ++i;
            continue;
        }
        if (m == 0xD8 || m == 0x01 || (m >= 0xD0 && m <= 0xD7)) {  // markers without a length
            i += 2;
            continue;
        }
        const size_t len = size_t(b[i + 2]) << 8 | b[i + 3];
        if (len < 2) return false;
        if (m >= 0xC0 && m <= 0xCF && m != 0xC4 && m != 0xC8 && m != 0xCC) {
            if (i + 9 > n) return false;
            height = int(size_t(b[i + 5]) << 8 | b[i + 6]);
            width = int(size_t(b[i + 7]) << 8 | b[i + 8]);
            return true;
        }
        i += 2 + len;
    }
    return false;
}

std::string refuse_encoded_image(const unsigned char* bytes, size_t size, double max_bytes) {
    int w = 0, h = 0;
    if (!image_header_size(bytes, size, w, h))
        return "not a PNG or JPEG image (the only image types glTF 2.0 itself allows)";
    const double values = double(w) * double(h) * 4.0;  // decoded as 8-bit RGBA
    if (values > kMaxTextureValues || values > max_bytes)
        return "its header claims " + std::to_string(w) + "x" + std::to_string(h) +
               " pixels, more than a texture may have (" +
               std::to_string(int64_t(kMaxTextureValues)) +
               " values) or than the memory limit allows; not decoded";
    return {};
}

Texture load_texture_file(const std::string& path, bool srgb) {
    check_input_file(path, "texture");
    ImageData img;
    std::string err = image_module(path).read(path, true, kMaxTextureValues, img);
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
