#pragma once
/// Part files: one process's share of a frame (a region of the image and a range of sample
/// indices) as an OpenEXR file: per-pixel mean R, G, B, the variance of each mean
/// (variance.R/G/B) and the sample count (samples), its data window placed in the full image's
/// display window, and the provenance that `ntraycer merge` checks in its metadata. A part of a
/// render with first-hit layers (--aov albedo, normal or depth) also holds albedo.R/G/B,
/// normal.X/Y/Z (means) and Z (the nearest distance), and names the layers in ntraycer:aov.
#include <string>
#include <vector>

#include "ntraycer/render/film.h"

namespace ntraycer {

/// What a part is a part of, and which share it holds.
struct PartInfo {
    std::string version;     ///< ntraycer version
    std::string scene_hash;  ///< hash of the scene file and every file it references (hex)
    std::string scene_file;  ///< scene path as given (informational)
    std::string settings;    ///< render_settings_key() of the render
    int image_width = 0, image_height = 0;      ///< full image
    int x0 = 0, y0 = 0, width = 0, height = 0;  ///< the region (data window)
    int sample_begin = 0, sample_end = 0;       ///< sample indices [begin, end)
    double render_seconds = 0;                  ///< render time of this part
    std::string aovs = "";  ///< the --aov layers the merged image gets (aov_list), "" for none
    bool adaptive = false;  ///< adaptive sampling: pixels hold from 1 to all of the range's samples
};

/// A part read back.
struct Part {
    std::string file;          ///< where it was read from
    PartInfo info;             ///< its provenance
    std::vector<float> rgb;    ///< mean, 3 per pixel of the region
    std::vector<float> var;    ///< variance of each mean, 3 per pixel
    std::vector<float> count;  ///< samples per pixel
    /// First-hit layers (when aovs holds albedo, normal or depth): per pixel the mean albedo
    /// (3) and normal (3) and the nearest first-hit distance (1); empty otherwise.
    std::vector<float> first_hit;
};

/// Writes a film as a part file (must end in .exr), atomically. Throws IoError.
void write_part(const std::string& path, const Film& film, const PartInfo& info);
/// Reads a part file, checking every field against the file. Throws IoError naming the file.
Part read_part(const std::string& path);

}  // namespace ntraycer
