#pragma once
/// Merging part files into one frame: provenance must agree, no sample of a pixel may be held
/// twice, every pixel must have samples; pixels combine by sample-count weights, and a part whose
/// mean disagrees with the others beyond its noise is flagged.
#include <string>
#include <vector>

#include "ntraycer/job/part_file.h"

namespace ntraycer {

/// A part flagged by the consistency check.
struct PartOutlier {
    std::string file;   ///< the part
    double z = 0;       ///< (its mean - the others' mean) / standard error, over shared pixels
    double mean = 0;    ///< its mean luminance over those pixels
    double others = 0;  ///< the other parts' mean luminance there
};

/// The merged frame and what the merge found.
struct MergeResult {
    int width = 0, height = 0;          ///< full image
    std::vector<float> rgb;             ///< merged mean, 3 per pixel
    std::vector<float> variance;        ///< variance of each merged mean, 3 per pixel
    std::string aovs;                   ///< the parts' --aov layers (aov_list)
    std::vector<float> first_hit;       ///< merged first-hit layers, 7 per pixel (see Part)
    int min_spp = 0, max_spp = 0;       ///< samples per pixel after merging
    double render_seconds = 0;          ///< sum over parts
    std::vector<std::string> warnings;  ///< gaps in sample ranges, uneven sample counts
    std::vector<PartOutlier> outliers;  ///< parts beyond `sigma` of the others
    std::vector<std::string> checked;   ///< one line per part the consistency check covered
};

/// Merges parts (at least one). Throws IoError when they belong to different scenes, settings or
/// versions, when two parts hold the same samples of a pixel, or when a pixel has no samples.
MergeResult merge_parts(const std::vector<Part>& parts, double sigma = 5.0);

}  // namespace ntraycer
