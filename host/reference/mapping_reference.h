// The double-precision reference of surface mapping (kernels/surface_mapping.md): one pixel's
// perturbed normal and shifted texture coordinates, written from the specification in
// plain C++, apart from the kernels' lane code (kernels/surface_mapping.h). Only texture
// sampling is shared (kernels/texture_sampling.h, as for the base maps).
#pragma once

#include <cstdint>

#include "host/texture/texture.h"

namespace clshade {

// The surface of one pixel: position p, interpolated normal n and tangent t (xyz, w the
// handedness) in the shading space; the eye's position there; the texture coordinates.
struct MappedSurface {
    double n[3];  // N' (unit), or the interpolated normal as given where nothing maps
    double uv[2]; // uv'
    bool mapped = false; // the material maps and the frame is not degenerate
};

// Applies material `material`'s mapping of `textures` (none: the inputs unchanged).
MappedSurface reference_map_surface(const SceneTextures& textures, uint32_t material, const double p[3],
                                    const double n[3], const double t[4], const double eye[3], const double uv[2]);

} // namespace clshade
