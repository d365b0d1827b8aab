#pragma once
/// What the importers share in mapping a file's material: the pbr material, or one of the four
/// simple materials where it is exactly that, and the report's description of it.
#include <string>
#include <vector>

#include "ntraycer/material/material.h"
#include "ntraycer/scene/scene_desc.h"

namespace ntraycer {

/// A mapped material and what the import report says of it.
struct MappedMaterial {
    Material material;
    std::string description;  ///< e.g. "pbr (baseColor 0.8 0.8 0.8, metallic 0, ...)"
    bool textured = false;    ///< some texture modifies it
};

/// p with its textures tx as the simplest material that is exactly the same: an untextured
/// smooth mirror (Metal), smooth clear glass with a volume (Dielectric), a surface without
/// specular reflection (Lambertian, or Emissive where it emits), its only texture the base
/// colour's untransformed; else p itself, its bindings appended to `table` (Pbr::textures).
MappedMaterial simplest_material(Pbr p, const PbrTextures& tx, std::vector<PbrTextures>& table);

/// The report's description of a pbr material and the maps it reads.
std::string describe_pbr(const Pbr& p, const PbrTextures& tx);

}  // namespace ntraycer
