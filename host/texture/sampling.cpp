#include "host/texture/sampling.h"

#include "host/common/errors.h"

namespace clshade {

void sample_texture(const SceneTextures& t, const ClsTextureBinding& b, double u, double v,
                    double rgba[4])
{
    const ClsTexelStore store = t.store();
    ClsColour c = cls_sample_texture(&store, &b, u, v);
    rgba[0] = c.r, rgba[1] = c.g, rgba[2] = c.b, rgba[3] = c.a;
}

void material_texture_colour(const SceneTextures& t, uint32_t material, double u, double v,
                             double rgba[4])
{
    CLS_CHECK_OP(material, <, t.materials.size());
    const ClsTexelStore store = t.store();
    ClsColour c = cls_material_texture(&store, &t.materials[material], u, v);
    rgba[0] = c.r, rgba[1] = c.g, rgba[2] = c.b, rgba[3] = c.a;
}

bool replaces_colour(const SceneTextures& t, uint32_t material)
{
    CLS_CHECK_OP(material, <, t.materials.size());
    return (t.materials[material].mode & CLS_TEX_REPLACE) != 0 &&
           (t.materials[material].base.flags & CLS_TEX_PRESENT) != 0;
}

bool mask_discards(const SceneTextures& t, uint32_t material, double u, double v)
{
    if (material >= t.masks.size() || (t.masks[material].flags & CLS_TEX_PRESENT) == 0)
        return false;
    const ClsTexelStore store = t.store();
    ClsColour c = cls_sample_texture(&store, &t.masks[material], u, v);
    const bool below = c.r < t.mask_thresholds[material];
    const bool invert = material < t.mask_inverts.size() && t.mask_inverts[material] != 0;
    return invert ? below : !below; // MTL map_d (opacity): discard below; mask_map: at or above
}

FragmentMask make_fragment_mask(const SceneTextures* textures)
{
    FragmentMask mask;
    if (textures == nullptr || !textures->any_mask)
        return mask;
    for (const ClsTextureBinding& b : textures->masks)
        mask.has_mask.push_back((b.flags & CLS_TEX_PRESENT) ? 1 : 0);
    mask.discard = [textures](uint32_t material, float u, float v) {
        return mask_discards(*textures, material, u, v);
    };
    return mask;
}

} // namespace clshade
