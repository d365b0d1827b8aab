#pragma once
/// Pinhole and thin-lens cameras. Right-handed, +Y up; fov is vertical; pixel (0,0) is top-left.
#include "ntraycer/core/ray.h"
#include "ntraycer/core/sampling.h"
#include "ntraycer/scene/scene_desc.h"

namespace ntraycer {

/// Generates primary rays.
class Camera {
public:
    /// Camera for an image of width x height pixels.
    Camera(const CameraDesc& d, int width, int height);
    /// Ray through film position (fx, fy) in pixels (fractional), using u_lens for the aperture.
    Ray generate(float fx, float fy, Vec2 u_lens) const;
    /// The angle one pixel spans at the image centre (radians), the spread of a ray's cone.
    float pixel_spread() const { return 2.f * half_h_ * inv_h_; }

private:
    Vec3 pos_, u_, v_, w_;
    float half_w_, half_h_;
    float inv_w_, inv_h_;
    float aperture_, focus_;
};

// Inline so that renderer.cpp's AVX2 tile kernel inlines it.
inline Ray Camera::generate(float fx, float fy, Vec2 u_lens) const {
    float sx = (2.f * fx * inv_w_ - 1.f) * half_w_;
    float sy = (1.f - 2.f * fy * inv_h_) * half_h_;
    Vec3 dir = sx * u_ + sy * v_ - w_;  // unit distance along -w
    if (aperture_ <= 0.f) return Ray{pos_, glm::normalize(dir), 0.f, kInfinity};
    Vec3 focus_point = pos_ + focus_ * dir;
    Vec2 lens = aperture_ * sample_concentric_disk(u_lens);
    Vec3 o = pos_ + lens.x * u_ + lens.y * v_;
    return Ray{o, glm::normalize(focus_point - o), 0.f, kInfinity};
}

}  // namespace ntraycer
