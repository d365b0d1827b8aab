#include "ntraycer/job/merge.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <tuple>

#include "ntraycer/core/error.h"

namespace ntraycer {

namespace {

void check_provenance(const Part& a, const Part& b) {
    auto refuse = [&](const std::string& what, const std::string& va, const std::string& vb) {
        throw IoError(b.file + ": cannot merge with " + a.file + ": different " + what + " (\"" +
                      vb + "\" vs \"" + va +
                      "\"); parts must come from the same scene files, "
                      "settings and ntraycer version");
    };
    const PartInfo &x = a.info, &y = b.info;
    if (x.scene_hash != y.scene_hash)
        refuse("scene (hash of the scene and its assets)", x.scene_hash, y.scene_hash);
    if (x.settings != y.settings) refuse("render settings", x.settings, y.settings);
    if (x.version != y.version) refuse("ntraycer version", x.version, y.version);
    if (x.aovs != y.aovs) refuse("--aov layers", x.aovs, y.aovs);
    if (x.adaptive != y.adaptive)
        refuse("adaptive sampling", x.adaptive ? "on" : "off", y.adaptive ? "on" : "off");
    if (x.image_width != y.image_width || x.image_height != y.image_height)
        refuse("image size", std::to_string(x.image_width) + "x" + std::to_string(x.image_height),
               std::to_string(y.image_width) + "x" + std::to_string(y.image_height));
}

}  // namespace

MergeResult merge_parts(const std::vector<Part>& parts, double sigma) {
    if (parts.empty()) throw IoError("merge: no part files given");
    for (size_t i = 1; i < parts.size(); ++i) check_provenance(parts[0], parts[i]);
    // No sample of any pixel twice.
    for (size_t i = 0; i < parts.size(); ++i)
        for (size_t j = i + 1; j < parts.size(); ++j) {
            const PartInfo &a = parts[i].info, &b = parts[j].info;
            int x0 = std::max(a.x0, b.x0), x1 = std::min(a.x0 + a.width, b.x0 + b.width);
            int y0 = std::max(a.y0, b.y0), y1 = std::min(a.y0 + a.height, b.y0 + b.height);
            int s0 = std::max(a.sample_begin, b.sample_begin),
                s1 = std::min(a.sample_end, b.sample_end);
            if (x0 < x1 && y0 < y1 && s0 < s1)
                throw IoError(parts[j].file + " and " + parts[i].file + " both hold samples [" +
                              std::to_string(s0) + ", " + std::to_string(s1) + ") of pixels (" +
                              std::to_string(x0) + ", " + std::to_string(y0) + ")-(" +
                              std::to_string(x1) + ", " + std::to_string(y1) +
                              "): overlapping parts (the same part twice, or splits that overlap)");
        }
    MergeResult r;
    r.width = parts[0].info.image_width;
    r.height = parts[0].info.image_height;
    const size_t npx = size_t(r.width) * r.height;
    // Per pixel: N = sum n, S = sum n m (per channel), W = sum n^2 var(m) (per channel).
    std::vector<double> N(npx, 0.0), S(npx * 3, 0.0), W(npx * 3, 0.0);
    // First-hit layers: sample-weighted sums of albedo and normal, the nearest distance.
    const bool first_hit = !parts[0].first_hit.empty();
    std::vector<double> F(first_hit ? npx * 6 : 0, 0.0);
    std::vector<float> Z(first_hit ? npx : 0, INFINITY);
    // Parts with fewer than 2 samples of a pixel have no variance estimate there.
    std::vector<int> unknown(npx, 0);
    for (const Part& p : parts) {
        const PartInfo& pi = p.info;
        r.render_seconds += pi.render_seconds;
        for (int y = 0; y < pi.height; ++y)
            for (int x = 0; x < pi.width; ++x) {
                size_t li = size_t(y) * pi.width + x;
                size_t gi = size_t(pi.y0 + y) * r.width + size_t(pi.x0 + x);
                double n = p.count[li];
                N[gi] += n;
                unknown[gi] += n < 2;
                for (int c = 0; c < 3; ++c) {
                    S[gi * 3 + c] += n * double(p.rgb[li * 3 + c]);
                    W[gi * 3 + c] += n * n * double(p.var[li * 3 + c]);
                }
                if (first_hit) {
                    for (int c = 0; c < 6; ++c)
                        F[gi * 6 + c] += n * double(p.first_hit[li * 7 + c]);
                    Z[gi] = std::min(Z[gi], p.first_hit[li * 7 + 6]);
                }
            }
    }
    size_t empty = 0, first_empty = 0;
    r.min_spp = 1 << 30;
    r.max_spp = 0;
    for (size_t i = 0; i < npx; ++i) {
        if (N[i] == 0 && empty++ == 0) first_empty = i;
        r.min_spp = std::min(r.min_spp, int(N[i]));
        r.max_spp = std::max(r.max_spp, int(N[i]));
    }
    if (empty)
        throw IoError("merge: " + std::to_string(empty) + " of " + std::to_string(npx) +
                      " pixels have no samples in any part, the first at (" +
                      std::to_string(first_empty % size_t(r.width)) + ", " +
                      std::to_string(first_empty / size_t(r.width)) +
                      "): a region part is missing");
    if (r.min_spp != r.max_spp && !parts[0].info.adaptive)
        r.warnings.push_back("pixels have between " + std::to_string(r.min_spp) + " and " +
                             std::to_string(r.max_spp) +
                             " samples: the parts cover the image unevenly (noise will differ)");
    // Gaps: parts of the same region should hold the samples [0, end) without holes.
    std::map<std::tuple<int, int, int, int>, std::vector<std::pair<int, int>>> by_region;
    for (const Part& p : parts)
        by_region[{p.info.x0, p.info.y0, p.info.width, p.info.height}].push_back(
            {p.info.sample_begin, p.info.sample_end});
    for (auto& [rect, ranges] : by_region) {
        std::sort(ranges.begin(), ranges.end());
        int at = 0;
        for (const auto& [b, e] : ranges) {
            if (b > at)
                r.warnings.push_back("samples [" + std::to_string(at) + ", " + std::to_string(b) +
                                     ") of the region at (" + std::to_string(std::get<0>(rect)) +
                                     ", " + std::to_string(std::get<1>(rect)) +
                                     ") are in no part: the image is unbiased but noisier than "
                                     "the sample range suggests");
            at = std::max(at, e);
        }
    }
    // Sample-count weighted mean. A pixel held by one part gets float(n m / n) == m exactly
    // (n m is exact in double), so region splits merge bit-identically.
    r.rgb.resize(npx * 3);
    r.variance.resize(npx * 3);
    for (size_t i = 0; i < npx; ++i)
        for (int c = 0; c < 3; ++c) {
            r.rgb[i * 3 + c] = float(S[i * 3 + c] / N[i]);
            r.variance[i * 3 + c] = float(W[i * 3 + c] / (N[i] * N[i]));
        }
    r.aovs = parts[0].info.aovs;
    if (first_hit) {
        r.first_hit.resize(npx * 7);
        for (size_t i = 0; i < npx; ++i) {
            for (int c = 0; c < 6; ++c) r.first_hit[i * 7 + c] = float(F[i * 6 + c] / N[i]);
            r.first_hit[i * 7 + 6] = Z[i];
        }
    }
    // Consistency: each part against the other parts on the pixels both have, comparing mean
    // luminance with the standard error of the difference (per-pixel variances of the means,
    // channels combined by the bound sd(Y) <= sum w_c sd(c), pixels independent).
    const double wY[3] = {0.2126, 0.7152, 0.0722};
    for (const Part& p : parts) {
        const PartInfo& pi = p.info;
        double dsum = 0, vsum = 0, mp = 0, mo = 0;
        size_t k = 0;
        for (int y = 0; y < pi.height; ++y)
            for (int x = 0; x < pi.width; ++x) {
                size_t li = size_t(y) * pi.width + x;
                size_t gi = size_t(pi.y0 + y) * r.width + size_t(pi.x0 + x);
                double n = p.count[li], no = N[gi] - n;
                // only where both sides have samples and variance estimates
                if (no <= 0 || n < 2 || unknown[gi] > 0) continue;
                double yp = 0, yo = 0, sdp = 0, sdo = 0;
                for (int c = 0; c < 3; ++c) {
                    double m = p.rgb[li * 3 + c];
                    double other = (S[gi * 3 + c] - n * m) / no;
                    double vo =
                        std::max(0.0, W[gi * 3 + c] - n * n * p.var[li * 3 + c]) / (no * no);
                    yp += wY[c] * m;
                    yo += wY[c] * other;
                    sdp += wY[c] * std::sqrt(double(p.var[li * 3 + c]));
                    sdo += wY[c] * std::sqrt(vo);
                }
                dsum += yp - yo;
                vsum += sdp * sdp + sdo * sdo;
                mp += yp;
                mo += yo;
                ++k;
            }
        if (k == 0) {
            r.checked.push_back(p.file +
                                ": not checked (no other part shares its pixels, or a "
                                "part there has fewer than 2 samples per pixel)");
            continue;
        }
        double z = vsum > 0 ? dsum / std::sqrt(vsum) : (dsum == 0 ? 0.0 : INFINITY);
        r.checked.push_back(p.file + ": mean luminance " + std::to_string(mp / double(k)) + " vs " +
                            std::to_string(mo / double(k)) + " in the others over " +
                            std::to_string(k) + " pixels, z = " + std::to_string(z));
        if (std::abs(z) > sigma) r.outliers.push_back({p.file, z, mp / double(k), mo / double(k)});
    }
    return r;
}

}  // namespace ntraycer
