// The STL reader: binary (80-byte header, uint32 count, 50 bytes a triangle) when the
// file's size is the one the count implies, else ASCII ("vertex x y z" lines, three per
// "outer loop"). Vertices with equal coordinates are welded into one, so that the mesh
// has shared vertices and smooth area-weighted normals.
#include <cmath>
#include <cstring>
#include <vector>

#include "host/errors.h"
#include "host/mesh_readers.h"
#include "host/mesh_text.h"

namespace clshade {
namespace {

// Welds positions: an open-addressing hash table from coordinates to their index in
// raw.positions (+0 and -0 are one value).
class Welder {
public:
    Welder(RawMesh& raw, size_t expected) : raw_(raw)
    {
        size_t size = 64;
        while (size < 2 * expected)
            size *= 2;
        slots_.assign(size, kEmpty);
        raw_.positions.reserve(expected);
    }

    uint32_t index(glm::vec3 p)
    {
        for (int k = 0; k < 3; ++k)
            if (p[k] == 0)
                p[k] = 0; // -0 as +0
        if (2 * (raw_.positions.size() + 1) > slots_.size())
            grow();
        const size_t mask = slots_.size() - 1;
        for (size_t s = hash(p) & mask;; s = (s + 1) & mask) {
            if (slots_[s] == kEmpty) {
                slots_[s] = static_cast<uint32_t>(raw_.positions.size());
                raw_.positions.push_back(p);
                return slots_[s];
            }
            if (raw_.positions[slots_[s]] == p)
                return slots_[s];
        }
    }

private:
    static constexpr uint32_t kEmpty = UINT32_MAX;

    static size_t hash(const glm::vec3& p)
    {
        uint32_t b[3];
        std::memcpy(b, &p, 12);
        uint64_t h = b[0] * 0x9E3779B97F4A7C15ull;
        h ^= (h >> 29) ^ (b[1] * 0xC2B2AE3D27D4EB4Full);
        h ^= (h >> 31) ^ (b[2] * 0x165667B19E3779F9ull);
        return static_cast<size_t>(h ^ (h >> 32));
    }

    void grow()
    {
        slots_.assign(2 * slots_.size(), kEmpty);
        const size_t mask = slots_.size() - 1;
        for (uint32_t i = 0; i < raw_.positions.size(); ++i) {
            size_t s = hash(raw_.positions[i]) & mask;
            while (slots_[s] != kEmpty)
                s = (s + 1) & mask;
            slots_[s] = i;
        }
    }

    RawMesh& raw_;
    std::vector<uint32_t> slots_;
};

RawMesh read_stl_binary(std::string_view text, uint32_t n, const std::string& name)
{
    RawMesh raw;
    Welder weld(raw, n); // about one vertex per two triangles in a closed mesh; grows
    raw.corners.reserve(3 * static_cast<size_t>(n));
    raw.polygon_ends.reserve(n);
    const char* triangle = text.data() + 84;
    for (uint32_t t = 0; t < n; ++t, triangle += 50) {
        float f[9];
        std::memcpy(f, triangle + 12, 36); // after the facet normal; little-endian hosts only
        for (int k = 0; k < 9; ++k)
            if (!std::isfinite(f[k]))
                throw input_error(name, ": triangle ", t, ": vertex ", k / 3, ": coordinate ", f[k],
                                  " is not finite, expected a finite number");
        for (int k = 0; k < 3; ++k)
            raw.corners.push_back(weld.index(glm::vec3(f[3 * k], f[3 * k + 1], f[3 * k + 2])));
        raw.end_polygon();
    }
    return raw;
}

RawMesh read_stl_ascii(std::string_view text, const std::string& name)
{
    RawMesh raw;
    Welder weld(raw, text.size() / 200);
    uint32_t loop[3];
    int in_loop = -1; // vertices of the current "outer loop" so far; -1 outside one
    mesh_text::Lines lines(text);
    std::string_view line;
    while (lines.next(line)) {
        size_t at = 0;
        const std::string_view key = mesh_text::next_token(line, at);
        if (key == "outer") {
            in_loop = 0;
        } else if (key == "vertex") {
            const size_t number = lines.number();
            auto where = [&] { return name + ": line " + std::to_string(number) + ": vertex"; };
            std::string_view value[3];
            size_t values = 0;
            for (std::string_view token = mesh_text::next_token(line, at); !token.empty();
                 token = mesh_text::next_token(line, at))
                if (values < 3)
                    value[values++] = token;
                else
                    ++values;
            if (values < 3)
                throw input_error(where(), ": ", values, " numbers, expected x y z");
            float p[3];
            for (int k = 0; k < 3; ++k)
                p[k] = static_cast<float>(mesh_text::checked_coordinate(value[k], where));
            // The first three vertices of a loop make its triangle.
            if (in_loop >= 0 && in_loop < 3)
                loop[in_loop] = weld.index(glm::vec3(p[0], p[1], p[2]));
            if (in_loop >= 0 && ++in_loop == 3) {
                raw.corners.insert(raw.corners.end(), loop, loop + 3);
                raw.end_polygon();
            }
        } else if (key == "endloop") {
            in_loop = -1;
        }
    }
    return raw;
}

} // namespace

RawMesh read_stl(std::string_view text, const std::string& name)
{
    if (text.size() >= 84) {
        uint32_t n = 0;
        std::memcpy(&n, text.data() + 80, 4);
        if (84 + 50 * static_cast<uint64_t>(n) == text.size())
            return read_stl_binary(text, n, name);
    }
    return read_stl_ascii(text, name);
}

} // namespace clshade
