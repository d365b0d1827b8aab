#pragma once
/// Film: per-pixel sums of samples (double precision) and of their squares, for the mean image
/// and its per-pixel variance.
#include <vector>

#include "ntraycer/core/math.h"

namespace ntraycer {

/// Accumulated radiance of every pixel.
class Film {
public:
    /// Black film of the given size.
    Film(int width, int height)
        : width_(width),
          height_(height),
          sum_(size_t(width) * height * 3, 0.0),
          sum_sq_(size_t(width) * height * 3, 0.0) {}
    int width() const { return width_; }    ///< width in pixels
    int height() const { return height_; }  ///< height in pixels
    /// Stores a pixel's totals (each pixel is written by exactly one task).
    void set(int x, int y, const double sum[3], const double sum_sq[3], int n) {
        size_t i = (size_t(y) * width_ + x) * 3;
        for (int c = 0; c < 3; ++c) {
            sum_[i + c] = sum[c];
            sum_sq_[i + c] = sum_sq[c];
        }
        samples_ = n;
    }
    /// Mean radiance of a pixel.
    Color mean(int x, int y) const {
        size_t i = (size_t(y) * width_ + x) * 3;
        double inv = samples_ > 0 ? 1.0 / samples_ : 0.0;
        return Color(float(sum_[i] * inv), float(sum_[i + 1] * inv), float(sum_[i + 2] * inv));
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
    std::vector<double> sum_, sum_sq_;
    int samples_ = 0;
};

}  // namespace ntraycer
