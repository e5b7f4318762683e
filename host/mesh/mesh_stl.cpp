// The STL reader: binary (80-byte header, uint32 count, 50 bytes a triangle) when the
// file's size is the one the count implies, else ASCII (the three "vertex x y z" lines
// after each "outer loop" make a triangle). Vertices with equal coordinates are welded into one, so that the mesh
// has shared vertices and smooth area-weighted normals.
#include <cmath>
#include <cstring>
#include <vector>

#include "host/common/errors.h"
#include "host/mesh/mesh_readers.h"
#include "host/mesh/mesh_text.h"

namespace clshade {
namespace {

// Welds positions: an open-addressing hash table from coordinates (their bits, +0 and -0
// as one) to their index in raw.positions.
class Welder {
public:
    Welder(RawMesh& raw, size_t expected) : raw_(raw)
    {
        size_t size = 64;
        while (size < 2 * expected)
            size *= 2;
        slots_.assign(size, Slot{0, 0, 0, kEmpty});
        raw_.positions.reserve(expected);
    }

    uint32_t index(const float* p)
    {
        uint32_t b[3];
        std::memcpy(b, p, 12);
        for (uint32_t& bits : b)
            if (bits == 0x80000000u)
                bits = 0; // -0 as +0
        if (2 * (raw_.positions.size() + 1) > slots_.size())
            grow();
        const size_t mask = slots_.size() - 1;
        for (size_t s = hash(b) & mask;; s = (s + 1) & mask) {
            Slot& slot = slots_[s];
            if (slot.index == kEmpty) {
                slot = Slot{b[0], b[1], b[2], static_cast<uint32_t>(raw_.positions.size())};
                float f[3];
                std::memcpy(f, b, 12);
                raw_.positions.emplace_back(f[0], f[1], f[2]);
                return slot.index;
            }
            if (slot.x == b[0] && slot.y == b[1] && slot.z == b[2])
                return slot.index;
        }
    }

private:
    static constexpr uint32_t kEmpty = UINT32_MAX;
    struct Slot {
        uint32_t x, y, z, index;
    };

    static size_t hash(const uint32_t* b)
    {
        uint64_t h = (b[0] * 0x9E3779B97F4A7C15ull) ^ (b[1] * 0xC2B2AE3D27D4EB4Full) ^ (b[2] * 0x165667B19E3779F9ull);
        return static_cast<size_t>(h ^ (h >> 29));
    }

    void grow()
    {
        std::vector<Slot> old(2 * slots_.size(), Slot{0, 0, 0, kEmpty});
        old.swap(slots_);
        const size_t mask = slots_.size() - 1;
        for (const Slot& slot : old) {
            if (slot.index == kEmpty)
                continue;
            const uint32_t b[3] = {slot.x, slot.y, slot.z};
            size_t s = hash(b) & mask;
            while (slots_[s].index != kEmpty)
                s = (s + 1) & mask;
            slots_[s] = slot;
        }
    }

    RawMesh& raw_;
    std::vector<Slot> slots_;
};

RawMesh read_stl_binary(std::string_view text, uint32_t n, const std::string& name)
{
    RawMesh raw;
    Welder weld(raw, n); // about one vertex per two triangles in a closed mesh; grows
    raw.corners.resize(3 * static_cast<size_t>(n));
    raw.triangles = n; // polygon_ends stays empty: all triangles
    const char* triangle = text.data() + 84;
    for (uint32_t t = 0; t < n; ++t, triangle += 50) {
        float f[9];
        std::memcpy(f, triangle + 12, 36); // after the facet normal; little-endian hosts only
        uint32_t bits[9];
        std::memcpy(bits, f, 36);
        bool finite = true;
        for (uint32_t b : bits)
            finite = finite && (b & 0x7F800000u) != 0x7F800000u;
        if (!finite)
            for (int k = 0; k < 9; ++k)
                if (!std::isfinite(f[k]))
                    throw input_error(name, ": triangle ", t, ": vertex ", k / 3, ": coordinate ", f[k],
                                      " is not finite, expected a finite number");
        for (int k = 0; k < 3; ++k)
            raw.corners[3 * static_cast<size_t>(t) + k] = weld.index(f + 3 * k);
    }
    return raw;
}

RawMesh read_stl_ascii(std::string_view text, const std::string& name)
{
    RawMesh raw;
    Welder weld(raw, text.size() / 200);
    uint32_t loop[3];
    int in_loop = -1; // vertices read after the last "outer loop"; -1 when not reading them
    mesh_text::Lines lines(text);
    std::string_view line;
    while (lines.next(line)) {
        size_t at = 0;
        const std::string_view key = mesh_text::next_token(line, at);
        const size_t number = lines.number();
        if (key == "outer") {
            in_loop = 0;
        } else if (key == "vertex") {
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
            if (in_loop >= 0) {
                loop[in_loop++] = weld.index(p);
                if (in_loop == 3) {
                    raw.corners.insert(raw.corners.end(), loop, loop + 3);
                    raw.end_polygon();
                    in_loop = -1; // what follows, up to the next "outer loop", is not read
                }
            }
        } else if (in_loop >= 0 && !key.empty()) {
            // The three lines after "outer loop" are the triangle's vertices.
            throw input_error(name, ": line ", number, ": ", mesh_text::quoted(key), " as vertex ", in_loop,
                              " of a facet's loop, expected \"vertex x y z\"");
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
