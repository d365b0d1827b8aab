#include "ntraycer/render/film.h"

namespace ntraycer {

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
