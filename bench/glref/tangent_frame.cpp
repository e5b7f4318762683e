// See tangent_frame.h.
#include "tangent_frame.h"

#include <algorithm>
#include <cmath>

namespace glref {
namespace {

// Any unit vector orthogonal to the unit vector n.
glm::dvec3 orthogonalTo(const glm::dvec3& n)
{
    const glm::dvec3 axis = std::abs(n.x) < 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
    return glm::normalize(glm::cross(axis, n));
}

// The angle at corner a of the triangle (a, b, c); 0 when an edge has length 0.
double cornerAngle(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c)
{
    const glm::dvec3 u = b - a, v = c - a;
    const double lu = glm::length(u), lv = glm::length(v);
    if (lu == 0 || lv == 0)
        return 0;
    return std::acos(std::clamp(glm::dot(u, v) / (lu * lv), -1.0, 1.0));
}

} // namespace

TangentFrame computeTangents(const TangentInput& in)
{
    const size_t nv = in.positions.size(), nt = in.triangles.size() / 3;
    // Per vertex, per handedness (0: +1, 1: -1): the angle-weighted sum, and whether any face
    // of that handedness touches the vertex.
    std::vector<glm::dvec3> sum[2] = {std::vector<glm::dvec3>(nv, glm::dvec3(0)),
                                      std::vector<glm::dvec3>(nv, glm::dvec3(0))};
    std::vector<bool> touched[2] = {std::vector<bool>(nv, false), std::vector<bool>(nv, false)};
    std::vector<int> faceSide(nt, 0); // 0: +1 or degenerate, 1: -1
    for (size_t t = 0; t < nt; ++t) {
        const uint32_t* v = &in.triangles[3 * t];
        const glm::dvec3 e1 = in.positions[v[1]] - in.positions[v[0]], e2 = in.positions[v[2]] - in.positions[v[0]];
        const glm::dvec2 d1 = in.uvs[v[1]] - in.uvs[v[0]], d2 = in.uvs[v[2]] - in.uvs[v[0]];
        const double det = d1.x * d2.y - d2.x * d1.y;
        if (det == 0)
            continue;
        const int side = det > 0 ? 0 : 1;
        faceSide[t] = side;
        // dP/du's direction: the unnormalised expression is dP/du times det, hence the sign
        // (the specification's "Changes": MikkTSpace's fS).
        const glm::dvec3 tf = (e1 * d2.y - e2 * d1.y) * (det > 0 ? 1.0 : -1.0);
        for (int k = 0; k < 3; ++k) {
            const uint32_t a = v[k], b = v[(k + 1) % 3], c = v[(k + 2) % 3];
            touched[side][a] = true;
            const glm::dvec3& n = in.normals[a];
            const glm::dvec3 projected = tf - n * glm::dot(n, tf);
            const double len = glm::length(projected);
            if (len > 0)
                sum[side][a] += projected / len * cornerAngle(in.positions[a], in.positions[b], in.positions[c]);
        }
    }

    TangentFrame out;
    auto tangent = [&](uint32_t v, int side) {
        const double len = glm::length(sum[side][v]);
        const glm::dvec3 t = len > 0 ? sum[side][v] / len : orthogonalTo(in.normals[v]);
        return glm::dvec4(t, side == 0 ? 1.0 : -1.0);
    };
    // copyOf[v]: the output vertex that faces of handedness -1 use at v.
    std::vector<uint32_t> copyOf(nv);
    for (uint32_t v = 0; v < nv; ++v) {
        out.source.push_back(v);
        out.tangents.push_back(tangent(v, touched[0][v] || !touched[1][v] ? 0 : 1));
        copyOf[v] = v;
    }
    for (uint32_t v = 0; v < nv; ++v) {
        if (touched[0][v] && touched[1][v]) {
            copyOf[v] = uint32_t(out.source.size());
            out.source.push_back(v);
            out.tangents.push_back(tangent(v, 1));
            ++out.splitVertices;
        }
    }
    out.triangles = in.triangles;
    for (size_t t = 0; t < nt; ++t) {
        if (faceSide[t] == 1) {
            for (int k = 0; k < 3; ++k)
                out.triangles[3 * t + k] = copyOf[in.triangles[3 * t + k]];
        }
    }
    return out;
}

} // namespace glref
