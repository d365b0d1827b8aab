#include "ntraycer/render/camera.h"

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

}  // namespace ntraycer
