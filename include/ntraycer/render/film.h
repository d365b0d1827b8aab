#pragma once
/// Film: per-pixel sums of samples (double precision) and of their squares, for the mean image
/// and its per-pixel variance.
#include <vector>

#include "ntraycer/core/math.h"

namespace ntraycer {

/// Accumulated radiance of every pixel: sums of all samples, of their squares, and of the
/// even-indexed samples alone, so the film splits into two independent half-buffers.
class Film {
public:
    /// Black film of the given size.
    Film(int width, int height)
        : width_(width),
          height_(height),
          sum_(size_t(width) * height * 3, 0.0),
          sum_sq_(size_t(width) * height * 3, 0.0),
          sum_even_(size_t(width) * height * 3, 0.0) {}
    int width() const { return width_; }    ///< width in pixels
    int height() const { return height_; }  ///< height in pixels
    /// Adds a pixel's totals for one pass (each pixel is written by exactly one task per pass).
    void add(int x, int y, const double sum[3], const double sum_sq[3], const double sum_even[3]) {
        size_t i = (size_t(y) * width_ + x) * 3;
        for (int c = 0; c < 3; ++c) {
            sum_[i + c] += sum[c];
            sum_sq_[i + c] += sum_sq[c];
            sum_even_[i + c] += sum_even[c];
        }
    }
    /// Records that every pixel now holds n samples (indices 0 .. n-1).
    void set_samples(int n) { samples_ = n; }
    /// Mean radiance of a pixel.
    Color mean(int x, int y) const {
        size_t i = (size_t(y) * width_ + x) * 3;
        double inv = samples_ > 0 ? 1.0 / samples_ : 0.0;
        return Color(float(sum_[i] * inv), float(sum_[i + 1] * inv), float(sum_[i + 2] * inv));
    }
    /// Mean of one half-buffer: half 0 holds the even sample indices, half 1 the odd ones.
    Color half_mean(int x, int y, int half) const {
        size_t i = (size_t(y) * width_ + x) * 3;
        int n_even = (samples_ + 1) / 2, n_odd = samples_ / 2;
        int n = half == 0 ? n_even : n_odd;
        if (n == 0) return Color(0.f);
        Color c;
        for (int k = 0; k < 3; ++k) c[k] = float((half == 0 ? sum_even_[i + k] : sum_[i + k] - sum_even_[i + k]) / n);
        return c;
    }
    /// Variance of the mean of channel c of a pixel (sample variance / n).
    double variance_of_mean(int x, int y, int c) const {
        size_t i = (size_t(y) * width_ + x) * 3 + c;
        if (samples_ < 2) return 0.0;
        double n = samples_, m = sum_[i] / n;
        return std::max(0.0, (sum_sq_[i] / n - m * m) * n / (n - 1)) / n;
    }
    /// Samples per pixel accumulated.
    int samples() const { return samples_; }
    /// Mean image as interleaved float RGB, row-major from the top.
    std::vector<float> pixels() const;

private:
    int width_, height_;
    std::vector<double> sum_, sum_sq_, sum_even_;
    int samples_ = 0;
};

}  // namespace ntraycer
