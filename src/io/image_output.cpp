#include "ntraycer/io/image_output.h"

#include <OpenImageIO/imageio.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include "ntraycer/core/error.h"
#include "ntraycer/io/atomic_file.h"
#include "ntraycer/io/file_ext.h"

namespace ntraycer {

namespace fs = std::filesystem;

namespace {

/// Little-endian PFM: "PF", size, scale -1 (little-endian), rows from the bottom.
void write_pfm(const fs::path& file, const std::vector<float>& rgb, int width, int height) {
    std::FILE* f = std::fopen(file.c_str(), "wb");
    if (!f) throw IoError(file.string() + ": cannot create file: " + std::strerror(errno));
    bool ok = std::fprintf(f, "PF\n%d %d\n-1.0\n", width, height) > 0;
    for (int y = height - 1; y >= 0 && ok; --y)
        ok = std::fwrite(rgb.data() + size_t(y) * width * 3, sizeof(float), size_t(width) * 3, f) ==
             size_t(width) * 3;
    ok = std::fclose(f) == 0 && ok;
    if (!ok) {
        std::error_code ec;
        fs::remove(file, ec);
        throw IoError(file.string() + ": cannot write image");
    }
}

}  // namespace

bool is_display_format(const std::string& path) {
    std::string e = lower_extension(path);
    return e == ".png" || e == ".jpg" || e == ".jpeg" || e == ".tif" || e == ".tiff";
}

std::string output_problem(const std::string& path) {
    std::string e = lower_extension(path);
    if (!is_display_format(path) && e != ".exr" && e != ".hdr" && e != ".pfm")
        return "unsupported output format \"" + (e.empty() ? std::string("(no extension)") : e) +
               "\"; use .png, .jpg, .tif (8-bit sRGB) or .exr, .hdr, .pfm (linear float)";
    fs::path dir = fs::path(path).parent_path();
    if (dir.empty()) dir = ".";
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) return "output folder \"" + dir.string() + "\" does not exist";
    if (access(dir.c_str(), W_OK) != 0)
        return "output folder \"" + dir.string() + "\" is not writable";
    if (fs::is_directory(path, ec)) return "\"" + path + "\" is a folder";
    return "";
}

float srgb_encode(float x) {
    x = std::clamp(x, 0.f, 1.f);
    return x <= 0.0031308f ? 12.92f * x : 1.055f * std::pow(x, 1.f / 2.4f) - 0.055f;
}

void write_image(const std::string& path, const std::vector<float>& rgb, int width, int height,
                 const ImageMetadata& meta, float exposure_stops) {
    std::string problem = output_problem(path);
    if (!problem.empty()) throw IoError(path + ": " + problem);
    const bool display = is_display_format(path);
    AtomicFile file(path);
    const fs::path tmp(file.temp_path());
    if (lower_extension(path) == ".pfm") {
        // Debian 12's OpenImageIO (2.4) reads PFM but has no PFM writer, so write it here.
        write_pfm(tmp, rgb, width, height);
        return file.commit();
    }
    auto out = OIIO::ImageOutput::create(path);
    if (!out) throw IoError(path + ": no image writer for this format: " + OIIO::geterror());
    OIIO::ImageSpec spec(width, height, 3, display ? OIIO::TypeDesc::UINT8 : OIIO::TypeDesc::FLOAT);
    spec.attribute("Software", "ntraycer");
    spec.attribute("ntraycer:spp", meta.spp);
    spec.attribute("ntraycer:seed", std::to_string(meta.seed));
    spec.attribute("ntraycer:integrator", meta.integrator);
    spec.attribute("ntraycer:render_seconds", float(meta.render_seconds));
    spec.attribute("ntraycer:scene_hash", meta.scene_hash);
    spec.attribute("ntraycer:scene_file", meta.scene_file);
    if (meta.interrupted) spec.attribute("ntraycer:interrupted", 1);
    if (!meta.settings.empty()) spec.attribute("ntraycer:settings", meta.settings);
    if (display)
        spec.attribute("oiio:ColorSpace", "sRGB");
    else
        spec.attribute("oiio:ColorSpace", "Linear");

    bool ok = out->open(tmp.string(), spec);
    if (ok) {
        if (display) {
            float scale = std::exp2(exposure_stops);
            std::vector<unsigned char> px(rgb.size());
            for (size_t i = 0; i < rgb.size(); ++i)
                px[i] = (unsigned char)std::lround(255.f * srgb_encode(rgb[i] * scale));
            ok = out->write_image(OIIO::TypeDesc::UINT8, px.data());
        } else {
            ok = out->write_image(OIIO::TypeDesc::FLOAT, rgb.data());
        }
        ok = out->close() && ok;
    }
    if (!ok) {
        throw IoError(path + ": cannot write image: " + out->geterror());
    }
    file.commit();
}

std::vector<float> read_image(const std::string& path, int& width, int& height) {
    auto in = OIIO::ImageInput::open(path);
    if (!in) throw IoError(path + ": cannot read image: " + OIIO::geterror());
    const OIIO::ImageSpec& spec = in->spec();
    width = spec.width;
    height = spec.height;
    int nc = spec.nchannels;
    std::vector<float> all(size_t(width) * height * nc);
    if (!in->read_image(0, 0, 0, nc, OIIO::TypeDesc::FLOAT, all.data()))
        throw IoError(path + ": " + in->geterror());
    bool srgb = spec.format == OIIO::TypeDesc::UINT8;
    std::vector<float> rgb(size_t(width) * height * 3);
    for (size_t i = 0; i < size_t(width) * height; ++i)
        for (int c = 0; c < 3; ++c) {
            float v = all[i * nc + std::min(c, nc - 1)];
            if (srgb) v = v <= 0.04045f ? v / 12.92f : std::pow((v + 0.055f) / 1.055f, 2.4f);
            rgb[i * 3 + c] = v;
        }
    return rgb;
}

}  // namespace ntraycer
