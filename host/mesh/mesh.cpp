#include "host/mesh/mesh.h"

#include <algorithm>
#include <cerrno>
#include <cfloat>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string_view>
#include <unordered_map>

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include "host/common/errors.h"
#include "host/common/file_names.h"
#include "host/mesh/mesh_header.h"
#include "host/mesh/mesh_readers.h"

namespace clshade {
namespace {

bool is_supported_extension(const std::string& extension)
{
    const std::string ext = lower_ascii(extension);
    return ext == ".obj" || ext == ".ply" || ext == ".off" || ext == ".stl";
}

// The bytes of a file: mapped read-only with its pages populated up front (no copy, no
// fresh memory to fault in), or read whole where mapping fails.
class FileBytes {
public:
    explicit FileBytes(const std::filesystem::path& file)
    {
        const int fd = ::open(file.c_str(), O_RDONLY | O_CLOEXEC);
        if (fd < 0)
            throw input_error(file.string(), ": cannot read mesh file: ", std::strerror(errno));
        struct stat st {};
        if (::fstat(fd, &st) == 0 && S_ISREG(st.st_mode) && st.st_size > 0) {
            void* map = ::mmap(nullptr, static_cast<size_t>(st.st_size), PROT_READ, MAP_PRIVATE | MAP_POPULATE, fd, 0);
            if (map != MAP_FAILED) {
                map_ = map;
                size_ = static_cast<size_t>(st.st_size);
            }
        }
        if (map_ == nullptr) {
            char buffer[65536];
            ssize_t n;
            while ((n = ::read(fd, buffer, sizeof buffer)) > 0)
                copy_.append(buffer, static_cast<size_t>(n));
            if (n < 0) {
                const int error = errno;
                ::close(fd);
                throw input_error(file.string(), ": cannot read mesh file: ", std::strerror(error));
            }
        }
        ::close(fd);
    }
    ~FileBytes()
    {
        if (map_ != nullptr)
            ::munmap(map_, size_);
    }
    FileBytes(const FileBytes&) = delete;
    FileBytes& operator=(const FileBytes&) = delete;

    std::string_view view() const
    {
        return map_ != nullptr ? std::string_view(static_cast<const char*>(map_), size_) : std::string_view(copy_);
    }

private:
    void* map_ = nullptr;
    size_t size_ = 0;
    std::string copy_;
};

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

Mesh load_mesh(const std::filesystem::path& file, size_t max_bytes)
{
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
    check_mesh_size(file, max_bytes); // before anything reads or reserves for the whole file
    const FileBytes bytes(file);
    const std::string_view text = bytes.view();
    const std::string ext = lower_ascii(file.extension().string());
    RawMesh raw = ext == ".obj"   ? read_obj(text, name)
                  : ext == ".ply" ? read_ply(text, name)
                  : ext == ".off" ? read_off(text, name)
                                  : read_stl(text, name);
    Mesh mesh = build_mesh(raw, name);
    validate_mesh(mesh, name);
    return mesh;
}

} // namespace clshade
