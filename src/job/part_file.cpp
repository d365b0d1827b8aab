#include "ntraycer/job/part_file.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "ntraycer/core/error.h"
#include "ntraycer/io/atomic_file.h"
#include "ntraycer/io/file_ext.h"
#include "ntraycer/io/image_module.h"
#include "ntraycer/io/input_file.h"
#include "ntraycer/job/aov.h"

namespace ntraycer {

namespace {
const std::vector<std::string> kChannels = {"R",          "G",          "B",         "samples",
                                            "variance.R", "variance.G", "variance.B"};
const std::vector<std::string> kFirstHitChannels = {"albedo.R", "albedo.G", "albedo.B", "normal.X",
                                                    "normal.Y", "normal.Z", "Z"};
}  // namespace

void write_part(const std::string& path, const Film& film, const PartInfo& info) {
    if (lower_extension(path) != ".exr")
        throw IoError(path + ": a part file must be OpenEXR (.exr)");
    const int w = film.width(), h = film.height();
    const bool first_hit = film.has_aux();
    ImageData img;
    img.width = w;
    img.height = h;
    img.channel_names = kChannels;
    if (first_hit)
        img.channel_names.insert(img.channel_names.end(), kFirstHitChannels.begin(),
                                 kFirstHitChannels.end());
    const int nc = int(img.channel_names.size());
    img.channels = nc;
    img.x = film.x0();
    img.y = film.y0();
    img.full_width = info.image_width;
    img.full_height = info.image_height;
    img.set("compression", std::string("zip"));
    img.set("Software", std::string("ntraycer"));
    img.set("ntraycer:part", 1);
    img.set("ntraycer:version", info.version);
    img.set("ntraycer:scene_hash", info.scene_hash);
    img.set("ntraycer:scene_file", info.scene_file);
    img.set("ntraycer:settings", info.settings);
    img.set("ntraycer:sample_begin", film.sample_begin());
    img.set("ntraycer:sample_end", film.sample_end());
    img.set("ntraycer:spp", film.samples());
    img.set("ntraycer:render_seconds", float(info.render_seconds));
    if (!info.aovs.empty()) img.set("ntraycer:aov", info.aovs);
    if (film.adaptive()) img.set("ntraycer:adaptive", 1);
    std::vector<float>& px = img.f32;
    px.resize(size_t(w) * h * nc);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            float* p = &px[(size_t(y) * w + x) * nc];
            Color m = film.mean(x, y);
            p[0] = m.x;
            p[1] = m.y;
            p[2] = m.z;
            p[3] = float(film.count(x, y));
            for (int c = 0; c < 3; ++c) p[4 + c] = float(film.variance_of_mean(x, y, c));
            if (first_hit) {
                const Color a = film.albedo(x, y);
                const Vec3 n = film.normal(x, y);
                const float v[7] = {a.x, a.y, a.z, n.x, n.y, n.z, film.depth(x, y)};
                std::copy_n(v, 7, p + 7);
            }
        }
    std::vector<unsigned char> bytes;
    std::string err = image_module(path).write(path, img, bytes);
    if (!err.empty()) throw IoError(path + ": cannot write part file: " + err);
    write_file_atomically(path, bytes.data(), bytes.size());
}

Part read_part(const std::string& path) {
    auto bad = [&](const std::string& what) {
        return IoError(path + ": not a usable part file: " + what);
    };
    check_input_file(path, "part file");
    ImageData spec;
    std::string err = image_module(path).read(path, false, double(1 << 30), spec);
    if (!err.empty()) throw IoError(path + ": cannot read: " + err);
    if (spec.get_int("ntraycer:part", 0) != 1)
        throw bad("it has no ntraycer:part metadata (write parts with render --samples/--region)");
    Part part;
    part.file = path;
    PartInfo& pi = part.info;
    pi.version = spec.get_string("ntraycer:version");
    pi.scene_hash = spec.get_string("ntraycer:scene_hash");
    pi.scene_file = spec.get_string("ntraycer:scene_file");
    pi.settings = spec.get_string("ntraycer:settings");
    pi.sample_begin = spec.get_int("ntraycer:sample_begin", -1);
    pi.sample_end = spec.get_int("ntraycer:sample_end", -1);
    pi.render_seconds = spec.get_float("ntraycer:render_seconds", 0.f);
    pi.aovs = spec.get_string("ntraycer:aov");
    pi.adaptive = spec.get_int("ntraycer:adaptive", 0) == 1;
    unsigned aovs = 0;
    if (!pi.aovs.empty()) {
        try {
            aovs = parse_aovs(pi.aovs);
        } catch (const UsageError&) {
            throw bad("its ntraycer:aov \"" + pi.aovs + "\" names no known layers");
        }
    }
    const bool first_hit = aovs_need_first_hit(aovs);
    pi.image_width = spec.full_width;
    pi.image_height = spec.full_height;
    pi.x0 = spec.x;
    pi.y0 = spec.y;
    pi.width = spec.width;
    pi.height = spec.height;
    if (pi.version.empty() || pi.scene_hash.empty() || pi.settings.empty())
        throw bad("version, scene hash or settings missing from its metadata");
    if (pi.sample_begin < 0 || pi.sample_end <= pi.sample_begin || pi.sample_end > (1 << 24))
        throw bad("its sample range [" + std::to_string(pi.sample_begin) + ", " +
                  std::to_string(pi.sample_end) + ") is not valid");
    if (pi.image_width < 1 || pi.image_height < 1 || pi.image_width > 65536 ||
        pi.image_height > 65536 || spec.full_x != 0 || spec.full_y != 0)
        throw bad("its display window is not a valid image size");
    if (pi.width < 1 || pi.height < 1 || pi.x0 < 0 || pi.y0 < 0 ||
        pi.x0 + pi.width > pi.image_width || pi.y0 + pi.height > pi.image_height || spec.depth != 1)
        throw bad("its data window is not inside its display window");
    int idx[7];
    for (size_t k = 0; k < kChannels.size(); ++k) {
        idx[k] = spec.channel_index(kChannels[k]);
        if (idx[k] < 0) throw bad("channel \"" + kChannels[k] + "\" is missing");
    }
    int fidx[7];
    if (first_hit)
        for (size_t k = 0; k < kFirstHitChannels.size(); ++k) {
            fidx[k] = spec.channel_index(kFirstHitChannels[k]);
            if (fidx[k] < 0)
                throw bad("channel \"" + kFirstHitChannels[k] +
                          "\" is missing (its ntraycer:aov is " + pi.aovs + ")");
        }
    const int nc = spec.channels;
    size_t n = size_t(pi.width) * pi.height;
    if (first_hit) part.first_hit.resize(n * 7);
    const std::vector<float>& all = spec.f32;
    part.rgb.resize(n * 3);
    part.var.resize(n * 3);
    part.count.resize(n);
    const float spp = float(pi.sample_end - pi.sample_begin);
    auto pixel = [&](size_t i) {  // "pixel (x, y)" in the full image
        return "pixel (" + std::to_string(pi.x0 + int(i % size_t(pi.width))) + ", " +
               std::to_string(pi.y0 + int(i / size_t(pi.width))) + ")";
    };
    for (size_t i = 0; i < n; ++i) {
        const float* p = &all[i * nc];
        for (int c = 0; c < 3; ++c) {
            part.rgb[i * 3 + c] = p[idx[c]];
            part.var[i * 3 + c] = p[idx[4 + c]];
        }
        part.count[i] = p[idx[3]];
        // Adaptive sampling stops pixels early: each holds the first 1..spp samples of the range.
        bool ok = pi.adaptive ? part.count[i] >= 1.f && part.count[i] <= spp &&
                                    part.count[i] == std::floor(part.count[i])
                              : part.count[i] == spp;
        for (int c = 0; c < 3; ++c)
            ok = ok && std::isfinite(part.rgb[i * 3 + c]) && part.rgb[i * 3 + c] >= 0.f &&
                 std::isfinite(part.var[i * 3 + c]) && part.var[i * 3 + c] >= 0.f;
        if (!ok)
            throw bad(pixel(i) +
                      " has a negative or non-finite value or a sample count other than " +
                      (pi.adaptive ? "1 to " : "") + std::to_string(int(spp)));
        if (first_hit) {
            float* f = &part.first_hit[i * 7];
            for (int k = 0; k < 7; ++k) f[k] = p[fidx[k]];
            bool fine = !(f[6] < 0.f) && !std::isnan(f[6]);  // +inf: nothing hit
            for (int k = 0; k < 6; ++k)
                fine = fine && std::isfinite(f[k]) && f[k] >= (k < 3 ? 0.f : -1.f) && f[k] <= 1.f;
            if (!fine)
                throw bad(pixel(i) +
                          " has an albedo outside [0, 1], a normal outside [-1, 1] or a "
                          "negative distance");
        }
    }
    return part;
}

}  // namespace ntraycer
