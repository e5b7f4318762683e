#include "host/mesh/tangents.h"

#include <cmath>

namespace clshade {
namespace {

// The angle at corner a of triangle (a, b, c); 0 where an edge has zero length.
double corner_angle(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c)
{
    const glm::dvec3 e1 = b - a, e2 = c - a;
    const double l1 = glm::length(e1), l2 = glm::length(e2);
    if (!(l1 > 0) || !(l2 > 0))
        return 0;
    return std::acos(std::fmax(-1.0, std::fmin(1.0, glm::dot(e1, e2) / (l1 * l2))));
}

// Any unit vector orthogonal to n (the x axis when n is zero).
glm::dvec3 any_orthogonal(const glm::dvec3& n)
{
    if (!(glm::dot(n, n) > 0))
        return {1, 0, 0};
    // The axis least aligned with n, made orthogonal to it.
    const glm::dvec3 a = std::fabs(n.x) <= std::fabs(n.y) && std::fabs(n.x) <= std::fabs(n.z) ? glm::dvec3(1, 0, 0)
                         : std::fabs(n.y) <= std::fabs(n.z)                                  ? glm::dvec3(0, 1, 0)
                                                                                              : glm::dvec3(0, 0, 1);
    return glm::normalize(a - n * glm::dot(n, a));
}

// A face's unnormalised tangent and handedness (0: degenerate uvs).
struct FaceTangent {
    glm::dvec3 t{0};
    int sign = 0;
};

FaceTangent face_tangent(const Mesh& m, const uint32_t* idx)
{
    const glm::dvec3 p0(m.positions[idx[0]]), p1(m.positions[idx[1]]), p2(m.positions[idx[2]]);
    const glm::dvec2 w0(m.uvs[idx[0]]), w1(m.uvs[idx[1]]), w2(m.uvs[idx[2]]);
    const glm::dvec3 e1 = p1 - p0, e2 = p2 - p0;
    const double du1 = w1.x - w0.x, dv1 = w1.y - w0.y, du2 = w2.x - w0.x, dv2 = w2.y - w0.y;
    const double det = du1 * dv2 - du2 * dv1;
    FaceTangent f;
    if (!(det != 0) || !std::isfinite(det))
        return f;
    // dP/du = (e1 dv2 - e2 dv1) / det: the sign of det keeps the direction of growing u
    // on mirrored faces (MikkTSpace's fS; kernels/surface_mapping.md, "Tangent frame").
    f.sign = det > 0 ? 1 : -1;
    f.t = (e1 * dv2 - e2 * dv1) * double(f.sign);
    return f;
}

} // namespace

Mesh with_tangents(const Mesh& mesh)
{
    const size_t n = mesh.positions.size();
    // Per vertex and handedness (0: +1, 1: -1): the angle-weighted sum of the projected
    // face tangents, and whether any face of that handedness touches the vertex.
    std::vector<glm::dvec3> sum[2] = {std::vector<glm::dvec3>(n, glm::dvec3(0)),
                                      std::vector<glm::dvec3>(n, glm::dvec3(0))};
    std::vector<uint8_t> used[2] = {std::vector<uint8_t>(n, 0), std::vector<uint8_t>(n, 0)};
    std::vector<int> face_sign(mesh.triangle_count(), 0);
    for (size_t f = 0; f < mesh.triangle_count(); ++f) {
        const uint32_t* idx = &mesh.indices[3 * f];
        const FaceTangent ft = face_tangent(mesh, idx);
        face_sign[f] = ft.sign;
        if (ft.sign == 0)
            continue;
        const int h = ft.sign > 0 ? 0 : 1;
        for (int k = 0; k < 3; ++k) {
            const uint32_t v = idx[k];
            const glm::dvec3 nv(mesh.normals[v]);
            const glm::dvec3 tp = ft.t - nv * glm::dot(nv, ft.t);
            const double len = glm::length(tp);
            used[h][v] = 1;
            if (!(len > 0) || !std::isfinite(len))
                continue;
            const double angle = corner_angle(glm::dvec3(mesh.positions[v]), glm::dvec3(mesh.positions[idx[(k + 1) % 3]]),
                                              glm::dvec3(mesh.positions[idx[(k + 2) % 3]]));
            sum[h][v] += (angle / len) * tp;
        }
    }
    Mesh out = mesh;
    out.tangents.resize(n);
    // Vertices with both handednesses: a copy takes the faces of handedness -1.
    std::vector<uint32_t> mirrored(n, UINT32_MAX);
    const auto tangent = [&](uint32_t v, int h) {
        const glm::dvec3 nv(mesh.normals[v]);
        const double len = glm::length(sum[h][v]);
        const glm::dvec3 t = len > 0 && std::isfinite(len) ? sum[h][v] / len : any_orthogonal(nv);
        return glm::vec4(glm::vec3(t), h == 0 ? 1.0f : -1.0f);
    };
    for (uint32_t v = 0; v < n; ++v) {
        if (used[0][v] && used[1][v]) {
            out.tangents[v] = tangent(v, 0);
            mirrored[v] = static_cast<uint32_t>(out.positions.size());
            out.positions.push_back(mesh.positions[v]);
            out.normals.push_back(mesh.normals[v]);
            out.uvs.push_back(mesh.uvs[v]);
            out.tangents.push_back(tangent(v, 1));
        } else {
            out.tangents[v] = tangent(v, used[1][v] ? 1 : 0);
        }
    }
    for (size_t f = 0; f < mesh.triangle_count(); ++f)
        if (face_sign[f] < 0)
            for (int k = 0; k < 3; ++k) {
                uint32_t& v = out.indices[3 * f + k];
                if (mirrored[v] != UINT32_MAX)
                    v = mirrored[v];
            }
    return out;
}

} // namespace clshade
