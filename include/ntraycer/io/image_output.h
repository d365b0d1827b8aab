#pragma once
/// Image output through OpenImageIO, chosen by extension: .png/.jpg/.tif are 8-bit sRGB
/// (exposure in stops, clamped), .exr/.hdr/.pfm are linear float. The file is written to a
/// temporary name in the same folder and renamed, so a failure never leaves a broken image.
#include <string>
#include <vector>

namespace ntraycer {

/// Facts recorded in the image's metadata.
struct ImageMetadata {
    int spp = 0;                  ///< samples per pixel
    unsigned long long seed = 0;  ///< random seed
    std::string integrator;       ///< strategy name
    double render_seconds = 0;    ///< render time
    std::string scene_hash;       ///< hash of the scene file's bytes (hex)
    std::string scene_file;       ///< scene path
    bool interrupted = false;     ///< the render was stopped early (spp is what completed)
    std::string settings;         ///< render settings key (merged images)
};

/// Checks that an image can be written to `path` before any work is done: throws UsageError for
/// an unknown extension, IoError for a folder that is missing or not writable, or a path that
/// is a folder. Each message starts with the path.
void check_output_path(const std::string& path);
/// Checks that a file can be created at `path` (its folder exists and is writable, and the path
/// is no folder); `what` names the file in the message ("output", "checkpoint"). Throws IoError.
void check_writable_path(const std::string& path, const std::string& what);
/// True if the extension is one of the 8-bit display formats.
bool is_display_format(const std::string& path);
/// True if write_image needs an image module for path (all but .pfm, which ntraycer writes
/// itself: Debian 12's OpenImageIO 2.4 reads PFM but has no PFM writer).
bool write_needs_image_module(const std::string& path);
/// Channels written after R, G, B (OpenEXR only): names, and per pixel names.size() floats,
/// interleaved, row-major from the top.
struct ExtraChannels {
    std::vector<std::string> names;
    std::vector<float> values;
};

/// Writes interleaved linear RGB floats (row-major from the top), with `extra` channels after
/// them (only into .exr; UsageError for another format). Throws IoError.
void write_image(const std::string& path, const std::vector<float>& rgb, int width, int height,
                 const ImageMetadata& meta, float exposure_stops = 0.f,
                 const ExtraChannels& extra = {});
/// Reads an image as interleaved linear RGB floats (sRGB 8-bit files are decoded). Throws IoError.
std::vector<float> read_image(const std::string& path, int& width, int& height);
/// sRGB transfer function of a linear value in [0,1].
float srgb_encode(float linear);

}  // namespace ntraycer
