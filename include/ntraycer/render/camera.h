#pragma once
/// Pinhole and thin-lens cameras. Right-handed, +Y up; fov is vertical; pixel (0,0) is top-left.
#include "ntraycer/core/ray.h"
#include "ntraycer/scene/scene_desc.h"

namespace ntraycer {

/// Generates primary rays.
class Camera {
public:
    /// Camera for an image of width x height pixels.
    Camera(const CameraDesc& d, int width, int height);
    /// Ray through film position (fx, fy) in pixels (fractional), using u_lens for the aperture.
    Ray generate(float fx, float fy, Vec2 u_lens) const;

private:
    Vec3 pos_, u_, v_, w_;
    float half_w_, half_h_;
    float inv_w_, inv_h_;
    float aperture_, focus_;
};

}  // namespace ntraycer
