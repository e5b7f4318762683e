#include "host/mesh.h"

#include <cmath>
#include <cstring>
#include <unordered_map>

// OpenMesh's property containers trip GCC 12's -Wmaybe-uninitialized inside std::vector
// when its templates are instantiated here; the warning is about OpenMesh's code.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>

#include "host/errors.h"

namespace clshade {
namespace {

struct MeshTraits : public OpenMesh::DefaultTraits {
    using Point = OpenMesh::Vec3f;
    using Normal = OpenMesh::Vec3f;
    using TexCoord2D = OpenMesh::Vec2f;
};
using OMesh = OpenMesh::TriMesh_ArrayKernelT<MeshTraits>;

bool is_supported_extension(std::string ext)
{
    for (char& c : ext)
        c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return ext == ".obj" || ext == ".ply" || ext == ".off" || ext == ".stl";
}

// OpenMesh reports problems on its own log streams; clshade reports them itself.
void silence_openmesh()
{
    static bool done = [] {
        omerr().disable();
        omlog().disable();
        omout().disable();
        return true;
    }();
    (void)done;
}

} // namespace

void compute_vertex_normals(Mesh& mesh)
{
    std::vector<glm::dvec3> sum(mesh.positions.size(), glm::dvec3(0));
    for (size_t t = 0; t < mesh.triangle_count(); ++t) {
        uint32_t a = mesh.indices[3 * t], b = mesh.indices[3 * t + 1], c = mesh.indices[3 * t + 2];
        glm::dvec3 pa(mesh.positions[a]), pb(mesh.positions[b]), pc(mesh.positions[c]);
        glm::dvec3 n = glm::cross(pb - pa, pc - pa); // length = twice the area
        sum[a] += n;
        sum[b] += n;
        sum[c] += n;
    }
    mesh.normals.resize(mesh.positions.size());
    for (size_t i = 0; i < sum.size(); ++i) {
        double len = glm::length(sum[i]);
        mesh.normals[i] = len > 0 ? glm::vec3(sum[i] / len) : glm::vec3(0);
    }
}

void validate_mesh(const Mesh& mesh, const std::string& what)
{
    if (mesh.indices.empty() || mesh.indices.size() % 3 != 0)
        throw input_error(what, ": the mesh has no faces, expected at least one triangle");
    for (size_t i = 0; i < mesh.positions.size(); ++i) {
        const glm::vec3& p = mesh.positions[i];
        if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
            throw input_error(what, ": vertex ", i, ": position (", p.x, ", ", p.y, ", ", p.z,
                              ") is not finite, expected finite coordinates");
    }
    for (size_t i = 0; i < mesh.indices.size(); ++i)
        if (mesh.indices[i] >= mesh.positions.size())
            throw input_error(what, ": face ", i / 3, ": vertex index ", mesh.indices[i],
                              " is out of range, expected < ", mesh.positions.size());
    if (mesh.normals.size() != mesh.positions.size() || mesh.uvs.size() != mesh.positions.size())
        throw input_error(what, ": ", mesh.normals.size(), " normals and ", mesh.uvs.size(),
                          " uvs for ", mesh.positions.size(), " vertices, expected one each");
}

Mesh load_mesh(const std::filesystem::path& file)
{
    silence_openmesh();
    const std::string name = file.string();
    std::error_code ec;
    if (!std::filesystem::is_regular_file(file, ec))
        throw input_error(name, ": cannot open mesh file (",
                          std::filesystem::exists(file, ec) ? "not a regular file" : "no such file",
                          ")");
    if (!is_supported_extension(file.extension().string()))
        throw input_error(name, ": unknown mesh format \"", file.extension().string(),
                          "\", expected .obj, .ply, .off or .stl");
    {
        std::FILE* probe = std::fopen(name.c_str(), "rb");
        if (probe == nullptr)
            throw input_error(name, ": cannot read mesh file: ", std::strerror(errno));
        std::fclose(probe);
    }

    OMesh om;
    om.request_vertex_normals();
    om.request_vertex_texcoords2D();
    om.request_halfedge_texcoords2D();
    OpenMesh::IO::Options options = OpenMesh::IO::Options::VertexNormal |
                                    OpenMesh::IO::Options::VertexTexCoord |
                                    OpenMesh::IO::Options::FaceTexCoord;
    if (!OpenMesh::IO::read_mesh(om, name, options))
        throw input_error(name, ": not a readable mesh (OpenMesh could not parse it)");
    if (om.n_faces() == 0)
        throw input_error(name, ": the mesh has no faces, expected at least one polygon");

    Mesh mesh;
    const bool file_normals = options.check(OpenMesh::IO::Options::VertexNormal);
    const bool corner_uvs = options.check(OpenMesh::IO::Options::FaceTexCoord);
    const bool vertex_uvs = options.check(OpenMesh::IO::Options::VertexTexCoord);
    mesh.has_normals = file_normals;
    mesh.has_uvs = corner_uvs || vertex_uvs;

    // One output vertex per distinct (OpenMesh vertex, texture coordinate bits) pair.
    struct Corner {
        uint32_t vertex, u_bits, v_bits;
        bool operator==(const Corner& o) const
        {
            return vertex == o.vertex && u_bits == o.u_bits && v_bits == o.v_bits;
        }
    };
    struct CornerHash {
        size_t operator()(const Corner& c) const
        {
            return (static_cast<size_t>(c.vertex) * 0x9E3779B97F4A7C15ull) ^
                   (static_cast<size_t>(c.u_bits) * 0xC2B2AE3D27D4EB4Full) ^ c.v_bits;
        }
    };
    std::unordered_map<Corner, uint32_t, CornerHash> remap;
    std::vector<uint32_t> source; // per output vertex: its OpenMesh vertex
    remap.reserve(om.n_vertices() * 2);
    mesh.indices.reserve(om.n_faces() * 3);
    for (const auto& face : om.faces()) {
        for (const auto& he : om.fh_range(face)) {
            auto vh = om.to_vertex_handle(he);
            OpenMesh::Vec2f uv(0, 0);
            if (corner_uvs)
                uv = om.texcoord2D(he);
            else if (vertex_uvs)
                uv = om.texcoord2D(vh);
            Corner corner{static_cast<uint32_t>(vh.idx()), 0, 0};
            std::memcpy(&corner.u_bits, &uv[0], 4);
            std::memcpy(&corner.v_bits, &uv[1], 4);
            auto [it, inserted] =
                remap.try_emplace(corner, static_cast<uint32_t>(mesh.positions.size()));
            if (inserted) {
                const auto& p = om.point(vh);
                const auto& n = om.normal(vh);
                mesh.positions.emplace_back(p[0], p[1], p[2]);
                mesh.normals.emplace_back(n[0], n[1], n[2]);
                mesh.uvs.emplace_back(uv[0], uv[1]);
                source.push_back(corner.vertex);
            }
            mesh.indices.push_back(it->second);
        }
    }
    if (!file_normals) {
        // Area-weighted normals over the welded mesh, so that vertices split at texture
        // seams keep one shared normal and the seams stay invisible.
        Mesh welded;
        welded.positions.resize(om.n_vertices());
        for (size_t i = 0; i < source.size(); ++i)
            welded.positions[source[i]] = mesh.positions[i];
        welded.indices.reserve(mesh.indices.size());
        for (uint32_t index : mesh.indices)
            welded.indices.push_back(source[index]);
        compute_vertex_normals(welded);
        for (size_t i = 0; i < source.size(); ++i)
            mesh.normals[i] = welded.normals[source[i]];
    } else
        for (auto& n : mesh.normals) {
            float len = glm::length(n);
            n = len > 0 && std::isfinite(len) ? n / len : glm::vec3(0);
        }
    validate_mesh(mesh, name);
    return mesh;
}

} // namespace clshade
