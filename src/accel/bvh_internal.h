#pragma once
// The two halves of Bvh::build, each in its own file: the binary binned-SAH build
// (bvh_build.cpp) and its collapse into the 8-wide tree (bvh_collapse.cpp).
#include <memory>
#include <span>
#include <vector>

#include "ntraycer/accel/bvh.h"

namespace ntraycer::bvh_internal {

/// The binary tree over the boxes (root first, `count` nodes); order receives the primitive
/// order its leaves index into.
std::unique_ptr<BvhNode[]> build_binary(std::span<const Aabb> boxes, const BvhBuildOptions& opt,
                                        std::vector<uint32_t>& order, size_t& count);
/// The SAH-optimal collapse of the binary tree into wide nodes (root first).
void collapse(const BvhNode* binary, size_t count, const BvhBuildOptions& opt,
              std::vector<BvhWideNode>& wide);

}  // namespace ntraycer::bvh_internal
