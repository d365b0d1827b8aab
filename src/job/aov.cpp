#include "ntraycer/job/aov.h"

#include <sstream>

#include "ntraycer/core/error.h"

namespace ntraycer {

namespace {
const std::pair<unsigned, const char*> kNames[] = {{kAovAlbedo, "albedo"},
                                                   {kAovNormal, "normal"},
                                                   {kAovDepth, "depth"},
                                                   {kAovVariance, "variance"}};
}

unsigned parse_aovs(const std::string& list) {
    unsigned out = 0;
    std::stringstream ss(list);
    for (std::string item; std::getline(ss, item, ',');) {
        unsigned bit = 0;
        for (const auto& [b, name] : kNames)
            if (item == name) bit = b;
        if (!bit)
            throw UsageError("--aov: unknown layer \"" + item +
                             "\"; expected a comma-separated list of albedo, normal, depth, "
                             "variance");
        out |= bit;
    }
    if (!out)
        throw UsageError(
            "--aov: expected a comma-separated list of albedo, normal, depth, variance");
    return out;
}

std::string aov_list(unsigned aovs) {
    std::string out;
    for (const auto& [b, name] : kNames)
        if (aovs & b) {
            if (!out.empty()) out += ',';
            out += name;
        }
    return out;
}

AovPlanes aov_planes(const Film& film, unsigned aovs) {
    NT_CHECK(film.has_aux() || !aovs_need_first_hit(aovs));
    AovPlanes p;
    for (int y = 0; y < film.height(); ++y)
        for (int x = 0; x < film.width(); ++x) {
            if (aovs & kAovAlbedo) {
                const Color a = film.albedo(x, y);
                p.albedo.insert(p.albedo.end(), {a.x, a.y, a.z});
            }
            if (aovs & kAovNormal) {
                const Vec3 nm = film.normal(x, y);
                p.normal.insert(p.normal.end(), {nm.x, nm.y, nm.z});
            }
            if (aovs & kAovDepth) p.depth.push_back(film.depth(x, y));
            if (aovs & kAovVariance)
                for (int c = 0; c < 3; ++c)
                    p.variance.push_back(float(film.variance_of_mean(x, y, c)));
        }
    return p;
}

ExtraChannels aov_channels(unsigned aovs, const AovPlanes& planes, size_t pixels) {
    struct Layer {
        unsigned bit;
        const std::vector<float>* plane;
        std::vector<std::string> names;
    };
    const Layer layers[] = {
        {kAovAlbedo, &planes.albedo, {"albedo.R", "albedo.G", "albedo.B"}},
        {kAovNormal, &planes.normal, {"normal.X", "normal.Y", "normal.Z"}},
        {kAovDepth, &planes.depth, {"Z"}},
        {kAovVariance, &planes.variance, {"variance.R", "variance.G", "variance.B"}}};
    ExtraChannels ex;
    for (const Layer& l : layers)
        if (aovs & l.bit) {
            NT_CHECK(l.plane->size() == pixels * l.names.size());
            ex.names.insert(ex.names.end(), l.names.begin(), l.names.end());
        }
    ex.values.reserve(pixels * ex.names.size());
    for (size_t i = 0; i < pixels; ++i)
        for (const Layer& l : layers)
            if (aovs & l.bit)
                for (size_t c = 0; c < l.names.size(); ++c)
                    ex.values.push_back((*l.plane)[i * l.names.size() + c]);
    return ex;
}

}  // namespace ntraycer
