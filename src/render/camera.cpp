#include "ntraycer/render/camera.h"

#include "ntraycer/core/sampling.h"

namespace ntraycer {

Camera::Camera(const CameraDesc& d, int width, int height) {
    pos_ = d.position;
    w_ = glm::normalize(d.position - d.look_at);  // camera looks down -w
    u_ = glm::normalize(glm::cross(d.up, w_));    // image right
    v_ = glm::cross(w_, u_);                      // image up
    half_h_ = std::tan(glm::radians(d.fov) * 0.5f);
    half_w_ = half_h_ * float(width) / float(height);
    inv_w_ = 1.f / float(width);
    inv_h_ = 1.f / float(height);
    aperture_ = d.thin_lens ? d.aperture : 0.f;
    focus_ = d.focus_distance > 0.f ? d.focus_distance : glm::length(d.look_at - d.position);
}

Ray Camera::generate(float fx, float fy, Vec2 u_lens) const {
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
