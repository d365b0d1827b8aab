#pragma once
/// Extra layers of an EXR image for denoisers and compositors (--aov): the first-hit albedo and
/// shading normal that Intel Open Image Denoise takes as auxiliary images, the nearest first-hit
/// distance (Z), and the variance of each pixel's mean. Albedo and normal are means over the
/// pixel's samples, so they are anti-aliased like the image; Z is the nearest sample's distance
/// (infinite where no sample hits anything), which parts merge exactly (a minimum).
#include <string>
#include <vector>

#include "ntraycer/io/image_output.h"
#include "ntraycer/render/film.h"

namespace ntraycer {

/// Which layers to write, as bits.
enum Aov : unsigned {
    kAovAlbedo = 1,    ///< albedo.R, albedo.G, albedo.B: in [0, 1]
    kAovNormal = 2,    ///< normal.X, normal.Y, normal.Z: world space, in [-1, 1]
    kAovDepth = 4,     ///< Z: distance from the camera to the nearest first hit
    kAovVariance = 8,  ///< variance.R, variance.G, variance.B: variance of the pixel's mean
};

/// Parses "albedo,normal,depth,variance" (any subset, any order); throws UsageError naming the
/// unknown entry and the valid ones.
unsigned parse_aovs(const std::string& list);
/// The canonical list of a set, e.g. "albedo,normal" ("" for none).
std::string aov_list(unsigned aovs);
/// Whether the set needs the film's first-hit buffers (albedo, normal or depth).
inline bool aovs_need_first_hit(unsigned aovs) {
    return (aovs & (kAovAlbedo | kAovNormal | kAovDepth)) != 0;
}
/// Per-pixel values the layers are made of, row-major: albedo and normal 3 per pixel, depth 1,
/// variance 3 (an empty plane is not written).
struct AovPlanes {
    std::vector<float> albedo, normal, depth, variance;
};
/// The planes of `aovs` from a film (which must have first-hit buffers if they are needed).
AovPlanes aov_planes(const Film& film, unsigned aovs);
/// The layers of `aovs`, from planes of `pixels` pixels that hold them.
ExtraChannels aov_channels(unsigned aovs, const AovPlanes& planes, size_t pixels);

}  // namespace ntraycer
