#include "host/testing/shapes.h"

#include <cmath>
#include <cstdio>
#include <fstream>

#include "host/common/errors.h"

namespace clshade {

Mesh make_uv_sphere(int rings, int segments, float radius)
{
    const double pi = 3.14159265358979323846;
    Mesh m;
    for (int i = 0; i <= rings; ++i) {
        const double theta = pi * i / rings; // from the north pole
        for (int j = 0; j <= segments; ++j) {
            const double phi = 2 * pi * j / segments;
            const glm::dvec3 n(std::sin(theta) * std::cos(phi), std::cos(theta), -std::sin(theta) * std::sin(phi));
            m.positions.emplace_back(n * static_cast<double>(radius));
            m.normals.emplace_back(n);
            m.uvs.emplace_back(static_cast<float>(j) / segments, 1.0f - static_cast<float>(i) / rings);
        }
    }
    auto at = [&](int i, int j) { return static_cast<uint32_t>(i * (segments + 1) + j); };
    for (int i = 0; i < rings; ++i)
        for (int j = 0; j < segments; ++j) {
            // Counter-clockwise seen from outside.
            if (i != 0)
                m.indices.insert(m.indices.end(), {at(i, j), at(i + 1, j), at(i, j + 1)});
            if (i != rings - 1)
                m.indices.insert(m.indices.end(), {at(i, j + 1), at(i + 1, j), at(i + 1, j + 1)});
        }
    m.has_normals = m.has_uvs = true;
    return m;
}

std::filesystem::path write_obj(const Mesh& mesh, const std::filesystem::path& file)
{
    if (file.has_parent_path())
        std::filesystem::create_directories(file.parent_path());
    std::ofstream out(file);
    out.precision(9);
    for (const auto& p : mesh.positions)
        out << "v " << p.x << ' ' << p.y << ' ' << p.z << '\n';
    for (const auto& t : mesh.uvs)
        out << "vt " << t.x << ' ' << t.y << '\n';
    for (const auto& n : mesh.normals)
        out << "vn " << n.x << ' ' << n.y << ' ' << n.z << '\n';
    for (size_t i = 0; i < mesh.indices.size(); i += 3) {
        out << 'f';
        for (int k = 0; k < 3; ++k) {
            const uint32_t v = mesh.indices[i + k] + 1;
            out << ' ' << v << '/' << v << '/' << v;
        }
        out << '\n';
    }
    out.close();
    if (!out)
        throw input_error(file.string(), ": cannot write the mesh file");
    return file;
}

} // namespace clshade
