#include "ntraycer/render/film.h"

#include "ntraycer/core/error.h"

namespace ntraycer {

void Film::accumulate(const Film& pass) {
    NT_CHECK(pass.width_ == width_ && pass.height_ == height_);
    NT_CHECK(pass.aux_.size() == aux_.size() && pass.done_ == done_);
    const size_t pixels = size_t(width_) * height_;
    for (size_t px = 0; px < pixels; ++px) {
        if (!done_.empty() && done_[px]) continue;  // a pass leaves such pixels unwritten
        for (size_t i = px * 3; i < px * 3 + 3; ++i) {
            sum_[i] += pass.sum_[i];
            sum_sq_[i] += pass.sum_sq_[i];
            sum_even_[i] += pass.sum_even_[i];
        }
        if (!aux_.empty()) {
            const size_t i = px * kAux;
            for (int c = 0; c < kAuxDepth; ++c) aux_[i + c] += pass.aux_[i + c];
            aux_[i + kAuxDepth] = std::min(aux_[i + kAuxDepth], pass.aux_[i + kAuxDepth]);
        }
    }
}

std::vector<float> Film::pixels() const {
    std::vector<float> px(size_t(width_) * height_ * 3);
    for (int y = 0; y < height_; ++y)
        for (int x = 0; x < width_; ++x) {
            Color c = mean(x, y);
            size_t i = (size_t(y) * width_ + x) * 3;
            px[i] = c.x;
            px[i + 1] = c.y;
            px[i + 2] = c.z;
        }
    return px;
}

}  // namespace ntraycer
