#pragma once
/// Film: per-pixel sums of samples (double precision) and of their squares, for the mean image
/// and its per-pixel variance, over a rectangle of the image (the whole image or a region) and a
/// contiguous range of sample indices.
#include <algorithm>
#include <cstdint>
#include <vector>

#include "ntraycer/core/math.h"

namespace ntraycer {

/// Accumulated radiance of every pixel of a rectangle: sums of all samples, of their squares,
/// and of the even-indexed samples alone, so the film splits into two independent half-buffers.
/// Pixel coordinates of add/mean are local to the rectangle, whose corner in the full image is
/// (x0, y0). The film holds the sample indices [sample_begin, sample_begin + samples).
class Film {
public:
    /// Black film of the given size, with its corner at (x0, y0) in the full image, whose
    /// first sample index will be sample_begin.
    /// With `aux`, it also keeps the first-hit layers for denoisers (see aux()).
    Film(int width, int height, int x0 = 0, int y0 = 0, int sample_begin = 0, bool aux = false)
        : width_(width),
          height_(height),
          x0_(x0),
          y0_(y0),
          sample_begin_(sample_begin),
          sum_(size_t(width) * height * 3, 0.0),
          sum_sq_(size_t(width) * height * 3, 0.0),
          sum_even_(size_t(width) * height * 3, 0.0) {
        if (aux) {
            aux_.assign(size_t(width) * height * kAux, 0.0);
            for (size_t i = kAuxDepth; i < aux_.size(); i += kAux) aux_[i] = kInfinity;
        }
    }

    /// Values per pixel of the first-hit layers: sums over samples of the albedo (3) and of
    /// the normal (3), and the nearest first-hit distance (a minimum, so parts merge exactly).
    static constexpr int kAux = 7;
    static constexpr int kAuxDepth = 6;  ///< index of the distance among a pixel's kAux values
    bool has_aux() const { return !aux_.empty(); }
    /// Adds a pixel's first-hit values for one pass (sums add, the distance takes the minimum).
    void add_aux(int x, int y, const double a[kAux]) {
        double* p = &aux_[(size_t(y) * width_ + x) * kAux];
        for (int c = 0; c < kAuxDepth; ++c) p[c] += a[c];
        p[kAuxDepth] = std::min(p[kAuxDepth], a[kAuxDepth]);
    }
    /// Replaces a pixel's first-hit values (a pass buffer).
    void set_aux(int x, int y, const double a[kAux]) {
        std::copy(a, a + kAux, &aux_[(size_t(y) * width_ + x) * kAux]);
    }
    /// Mean first-hit albedo of a pixel.
    Color albedo(int x, int y) const { return aux_mean(x, y, 0); }
    /// Mean first-hit shading normal of a pixel (not renormalised; zero where nothing is hit).
    Vec3 normal(int x, int y) const { return aux_mean(x, y, 3); }
    /// Nearest first-hit distance of a pixel's samples (infinite where none hit anything).
    float depth(int x, int y) const {
        return float(aux_[(size_t(y) * width_ + x) * kAux + kAuxDepth]);
    }
    int width() const { return width_; }    ///< width in pixels
    int height() const { return height_; }  ///< height in pixels
    int x0() const { return x0_; }          ///< left column in the full image
    int y0() const { return y0_; }          ///< top row in the full image
    /// Adds a pixel's totals for one pass (each pixel is written by exactly one task per pass).
    void add(int x, int y, const double sum[3], const double sum_sq[3], const double sum_even[3]) {
        size_t i = (size_t(y) * width_ + x) * 3;
        for (int c = 0; c < 3; ++c) {
            sum_[i + c] += sum[c];
            sum_sq_[i + c] += sum_sq[c];
            sum_even_[i + c] += sum_even[c];
        }
    }
    /// Replaces a pixel's totals (a pass buffer, written once per pixel per pass).
    void set(int x, int y, const double sum[3], const double sum_sq[3], const double sum_even[3]) {
        size_t i = (size_t(y) * width_ + x) * 3;
        for (int c = 0; c < 3; ++c) {
            sum_[i + c] = sum[c];
            sum_sq_[i + c] = sum_sq[c];
            sum_even_[i + c] = sum_even[c];
        }
    }
    /// Adds every pixel of a pass buffer of the same rectangle (the same arithmetic as add());
    /// with adaptive sampling only the pixels still sampled.
    void accumulate(const Film& pass);
    /// Records that every pixel still sampled now holds n samples (indices sample_begin ..
    /// sample_begin+n-1).
    void set_samples(int n) {
        samples_ = n;
        for (size_t i = 0; i < count_.size(); ++i)
            if (!done_[i]) count_[i] = n;
    }

    /// Adaptive sampling: from now on each pixel has its own sample count, and a pixel marked
    /// done (set_done) keeps its samples [sample_begin, sample_begin + count) while the others
    /// go on. Without it every pixel holds samples() samples.
    void enable_adaptive() {
        if (adaptive()) return;
        count_.assign(size_t(width_) * height_, samples_);
        done_.assign(size_t(width_) * height_, 0);
    }
    bool adaptive() const { return !count_.empty(); }
    /// Samples a pixel holds.
    int count(int x, int y) const {
        return count_.empty() ? samples_ : count_[size_t(y) * width_ + x];
    }
    /// Whether a pixel is no longer sampled (adaptive sampling found it converged).
    bool done(int x, int y) const { return !done_.empty() && done_[size_t(y) * width_ + x]; }
    void set_done(int x, int y) { done_[size_t(y) * width_ + x] = 1; }
    /// Pixels no longer sampled.
    size_t done_count() const {
        size_t n = 0;
        for (uint8_t d : done_) n += d;
        return n;
    }
    /// The same pixels marked done as `other` (a pass buffer follows its film; its own counts
    /// are never read).
    void copy_done(const Film& other) { done_ = other.done_; }
    /// Per-pixel sample counts (empty without adaptive sampling), for checkpoints.
    std::vector<int32_t>& counts() { return count_; }
    const std::vector<int32_t>& counts() const { return count_; }  ///< per-pixel counts

    /// Mean radiance of a pixel.
    Color mean(int x, int y) const {
        size_t i = (size_t(y) * width_ + x) * 3;
        const int n = count(x, y);
        double inv = n > 0 ? 1.0 / n : 0.0;
        return Color(float(sum_[i] * inv), float(sum_[i + 1] * inv), float(sum_[i + 2] * inv));
    }
    /// Samples of the even (half 0) or odd (half 1) sample indices a pixel holds.
    int half_samples(int x, int y, int half) const {
        const int n = count(x, y);
        int b = sample_begin_, e = sample_begin_ + n;
        int even = (e + 1) / 2 - (b + 1) / 2;
        return half == 0 ? even : n - even;
    }
    /// Mean of one half-buffer: half 0 holds the even sample indices, half 1 the odd ones.
    Color half_mean(int x, int y, int half) const {
        size_t i = (size_t(y) * width_ + x) * 3;
        int n = half_samples(x, y, half);
        if (n == 0) return Color(0.f);
        Color c;
        for (int k = 0; k < 3; ++k)
            c[k] = float((half == 0 ? sum_even_[i + k] : sum_[i + k] - sum_even_[i + k]) / n);
        return c;
    }
    /// Variance of the mean of channel c of a pixel (sample variance / n).
    double variance_of_mean(int x, int y, int c) const {
        size_t i = (size_t(y) * width_ + x) * 3 + c;
        const int count_here = count(x, y);
        if (count_here < 2) return 0.0;
        double n = count_here, m = sum_[i] / n;
        return std::max(0.0, (sum_sq_[i] / n - m * m) * n / (n - 1)) / n;
    }
    /// Samples per pixel accumulated (with adaptive sampling: by the pixels still sampled, the
    /// most any pixel holds).
    int samples() const { return samples_; }
    /// First sample index held.
    int sample_begin() const { return sample_begin_; }
    /// One past the last sample index held.
    int sample_end() const { return sample_begin_ + samples_; }
    /// Mean image as interleaved float RGB, row-major from the top.
    std::vector<float> pixels() const;

    /// Raw sums (interleaved RGB, row-major), for checkpoints.
    std::vector<double>& sums() { return sum_; }
    std::vector<double>& sums_sq() { return sum_sq_; }              ///< raw sums of squares
    std::vector<double>& sums_even() { return sum_even_; }          ///< raw sums of even samples
    const std::vector<double>& sums() const { return sum_; }        ///< raw sums
    const std::vector<double>& sums_sq() const { return sum_sq_; }  ///< of squares
    const std::vector<double>& sums_even() const { return sum_even_; }  ///< of even samples

    /// Raw first-hit values (kAux per pixel, row-major; empty without aux), for checkpoints.
    std::vector<double>& aux() { return aux_; }
    const std::vector<double>& aux() const { return aux_; }  ///< raw first-hit values

    /// Bytes a film of this many pixels holds (for memory estimates).
    static double bytes_for(double pixels, bool aux = false) {
        return pixels * (9.0 + (aux ? kAux : 0)) * sizeof(double);
    }

private:
    Vec3 aux_mean(int x, int y, int at) const {
        const double* p = &aux_[(size_t(y) * width_ + x) * kAux + at];
        const int n = count(x, y);
        double inv = n > 0 ? 1.0 / n : 0.0;
        return Vec3(float(p[0] * inv), float(p[1] * inv), float(p[2] * inv));
    }

    int width_, height_, x0_, y0_, sample_begin_;
    std::vector<double> sum_, sum_sq_, sum_even_;
    std::vector<double> aux_;
    std::vector<int32_t> count_;  // adaptive sampling: samples per pixel
    std::vector<uint8_t> done_;   // adaptive sampling: 1 where a pixel is no longer sampled
    int samples_ = 0;
};

}  // namespace ntraycer
