#include "ntraycer/render/metrics.h"

#include <cmath>

#include "ntraycer/core/error.h"

namespace ntraycer {

namespace {

template <typename F>
double mean_over(const std::vector<float>& img, const std::vector<float>& ref, F&& f) {
    NT_CHECK(img.size() == ref.size() && !img.empty());
    double s = 0;
    for (size_t i = 0; i < img.size(); ++i) s += f(double(img[i]), double(ref[i]));
    return s / double(img.size());
}

}  // namespace

double rmse(const std::vector<float>& img, const std::vector<float>& ref) {
    return std::sqrt(mean_over(img, ref, [](double a, double r) { return (a - r) * (a - r); }));
}

double rel_mse(const std::vector<float>& img, const std::vector<float>& ref, double eps) {
    return mean_over(img, ref,
                     [eps](double a, double r) { return (a - r) * (a - r) / (r * r + eps); });
}

double mae(const std::vector<float>& img, const std::vector<float>& ref) {
    return mean_over(img, ref, [](double a, double r) { return std::abs(a - r); });
}

double mean_bias(const std::vector<float>& img, const std::vector<float>& ref) {
    return mean_over(img, ref, [](double a, double r) { return a - r; });
}

double half_buffer_rel_mse(const Film& f, double eps) {
    NT_CHECK(f.samples() >= 2);
    double s = 0;
    for (int y = 0; y < f.height(); ++y)
        for (int x = 0; x < f.width(); ++x) {
            Color a = f.half_mean(x, y, 0), b = f.half_mean(x, y, 1), m = f.mean(x, y);
            for (int c = 0; c < 3; ++c) {
                double d = double(a[c]) - double(b[c]);
                s += 0.25 * d * d / (double(m[c]) * m[c] + eps);
            }
        }
    return s / (3.0 * f.width() * f.height());
}

}  // namespace ntraycer
