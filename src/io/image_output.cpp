#include "ntraycer/io/image_output.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "ntraycer/core/error.h"
#include "ntraycer/io/atomic_file.h"
#include "ntraycer/io/file_ext.h"
#include "ntraycer/io/image_module.h"
#include "ntraycer/io/input_file.h"
#include "ntraycer/material/texture.h"

namespace ntraycer {

namespace fs = std::filesystem;

namespace {

/// Little-endian PFM: "PF", size, scale -1 (little-endian), rows from the bottom.
std::string encode_pfm(const std::vector<float>& rgb, int width, int height) {
    std::string bytes = "PF\n" + std::to_string(width) + " " + std::to_string(height) + "\n-1.0\n";
    const size_t row = size_t(width) * 3 * sizeof(float);
    for (int y = height - 1; y >= 0; --y)
        bytes.append(reinterpret_cast<const char*>(rgb.data() + size_t(y) * width * 3), row);
    return bytes;
}

}  // namespace

bool is_display_format(const std::string& path) {
    std::string e = lower_extension(path);
    return e == ".png" || e == ".jpg" || e == ".jpeg" || e == ".tif" || e == ".tiff";
}

bool write_needs_image_module(const std::string& path) { return lower_extension(path) != ".pfm"; }

void check_output_path(const std::string& path) {
    std::string e = lower_extension(path);
    if (!is_display_format(path) && e != ".exr" && e != ".hdr" && e != ".pfm")
        throw UsageError(
            path + ": unsupported output format \"" +
            (e.empty() ? std::string("(no extension)") : e) +
            "\"; use .png, .jpg, .tif (8-bit sRGB) or .exr, .hdr, .pfm (linear float)");
    check_writable_path(path, "output");
}

void check_writable_path(const std::string& path, const std::string& what) {
    fs::path dir = fs::path(path).parent_path();
    if (dir.empty()) dir = ".";
    std::error_code ec;
    if (!fs::is_directory(dir, ec))
        throw IoError(path + ": " + what + " folder \"" + dir.string() + "\" does not exist");
    if (access(dir.c_str(), W_OK) != 0)
        throw IoError(path + ": " + what + " folder \"" + dir.string() + "\" is not writable");
    if (fs::is_directory(path, ec)) throw IoError(path + ": \"" + path + "\" is a folder");
}

float srgb_encode(float x) {
    x = std::clamp(x, 0.f, 1.f);
    return x <= 0.0031308f ? 12.92f * x : 1.055f * std::pow(x, 1.f / 2.4f) - 0.055f;
}

void write_image(const std::string& path, const std::vector<float>& rgb, int width, int height,
                 const ImageMetadata& meta, float exposure_stops, const ExtraChannels& extra) {
    check_output_path(path);
    const bool display = is_display_format(path);
    const size_t nx = extra.names.size(), npx = size_t(width) * size_t(height);
    if (nx && lower_extension(path) != ".exr")
        throw UsageError(path + ": extra layers (--aov) need an OpenEXR (.exr) output");
    NT_CHECK(extra.values.size() == npx * nx && rgb.size() == npx * 3);
    if (!write_needs_image_module(path)) {
        const std::string bytes = encode_pfm(rgb, width, height);
        return write_file_atomically(path, bytes.data(), bytes.size());
    }
    ImageData img;
    img.width = width;
    img.height = height;
    img.channels = 3;
    img.uint8 = display;
    img.set("Software", std::string("ntraycer"));
    // OpenEXR keeps typed attributes; PNG, JPEG and TIFF keep only text ones (OpenImageIO drops
    // the others), so there the numbers are written as text.
    const bool typed = lower_extension(path) == ".exr";
    auto set_number = [&](const std::string& name, double v, bool integer) {
        if (typed && integer)
            img.set(name, int(v));
        else if (typed)
            img.set(name, float(v));
        else
            img.set(name, integer ? std::to_string(int64_t(v)) : std::to_string(v));
    };
    set_number("ntraycer:spp", meta.spp, true);
    img.set("ntraycer:seed", std::to_string(meta.seed));
    img.set("ntraycer:integrator", meta.integrator);
    set_number("ntraycer:render_seconds", meta.render_seconds, false);
    img.set("ntraycer:scene_hash", meta.scene_hash);
    img.set("ntraycer:scene_file", meta.scene_file);
    if (meta.interrupted) set_number("ntraycer:interrupted", 1, true);
    if (meta.interrupted)
        img.set("ImageDescription",
                "interrupted: " + std::to_string(meta.spp) + " samples per pixel completed");
    if (!meta.settings.empty()) img.set("ntraycer:settings", meta.settings);
    img.set("oiio:ColorSpace", std::string(display ? "sRGB" : "Linear"));
    if (display) {
        float scale = std::exp2(exposure_stops);
        img.u8.resize(rgb.size());
        for (size_t i = 0; i < rgb.size(); ++i)
            img.u8[i] = (unsigned char)std::lround(255.f * srgb_encode(rgb[i] * scale));
    } else if (nx == 0) {
        img.f32 = rgb;
    } else {
        img.channels = int(3 + nx);
        img.channel_names = {"R", "G", "B"};
        img.channel_names.insert(img.channel_names.end(), extra.names.begin(), extra.names.end());
        img.f32.resize(npx * (3 + nx));
        for (size_t i = 0; i < npx; ++i) {
            float* p = &img.f32[i * (3 + nx)];
            std::copy_n(&rgb[i * 3], 3, p);
            std::copy_n(&extra.values[i * nx], nx, p + 3);
        }
    }
    std::vector<unsigned char> bytes;
    std::string err = image_module(path).write(path, img, bytes);
    if (!err.empty()) throw IoError(path + ": " + err);
    write_file_atomically(path, bytes.data(), bytes.size());
}

std::vector<float> read_image(const std::string& path, int& width, int& height) {
    check_input_file(path, "image");
    ImageData img;
    std::string err = image_module(path).read(path, false, double(1 << 30), img);
    if (!err.empty()) throw IoError(path + ": cannot read image: " + err);
    if (img.depth != 1) throw IoError(path + ": cannot read image: a volume image");
    width = img.width;
    height = img.height;
    const int nc = img.channels;
    const bool srgb = img.file_uint8;
    std::vector<float> rgb(size_t(width) * height * 3);
    for (size_t i = 0; i < size_t(width) * height; ++i)
        for (int c = 0; c < 3; ++c) {
            float v = img.f32[i * nc + std::min(c, nc - 1)];
            if (srgb) v = srgb_to_linear(v);
            rgb[i * 3 + c] = v;
        }
    return rgb;
}

}  // namespace ntraycer
