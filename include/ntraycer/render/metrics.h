#pragma once
/// Image error metrics against a reference, and the reference-free estimate from two
/// independent half-buffers.
#include <vector>

#include "ntraycer/render/film.h"

namespace ntraycer {

/// Default epsilon of the relative MSE denominator (ref^2 + eps).
inline constexpr double kRelMseEpsilon = 1e-2;

/// Root mean squared error over all channels of two interleaved RGB images of equal size.
double rmse(const std::vector<float>& img, const std::vector<float>& ref);
/// Mean over channels of (img - ref)^2 / (ref^2 + eps).
double rel_mse(const std::vector<float>& img, const std::vector<float>& ref,
               double eps = kRelMseEpsilon);
/// Mean absolute error over all channels.
double mae(const std::vector<float>& img, const std::vector<float>& ref);
/// Bias of the mean: mean(img) - mean(ref) over all channels.
double mean_bias(const std::vector<float>& img, const std::vector<float>& ref);
/// relMSE of the film's mean image estimated without a reference: the two half-buffers A (even
/// samples) and B (odd samples) are independent, so E[(A - B)^2] / 4 estimates the variance of
/// their average. Needs at least 2 samples.
double half_buffer_rel_mse(const Film& film, double eps = kRelMseEpsilon);

}  // namespace ntraycer
