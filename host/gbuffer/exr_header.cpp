#include "host/gbuffer/exr_header.h"

#include <algorithm>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "host/common/errors.h"

namespace clshade {
namespace {

// The largest tile accepted: OpenEXR allocates a tile's buffers (and its compressor's)
// by the stated tile size, at 4 bytes a channel; 4096x4096 RGBA is 256 MiB.
constexpr uint64_t kMaxTileBytes = uint64_t(256) << 20;

// The fields of one part's header that decide what opening it allocates.
struct Part {
    bool has_window = false;
    int64_t x0 = 0, y0 = 0, x1 = -1, y1 = -1; // dataWindow, inclusive
    int compression = 0;
    bool has_tiles = false;
    uint32_t tile_x = 0, tile_y = 0;
    int64_t chunk_count = -1; // multi-part files state it
    int channels = 0;
    std::string type; // multi-part: scanlineimage, tiledimage, deepscanline, deeptile
};

// Scanlines per chunk of each compression (OpenEXR's Compression enum); unknown values
// get the largest, which gives the smallest (safe) lower bound on the chunk count.
int lines_per_chunk(int compression)
{
    static const int kLines[] = {1, 1, 1, 16, 32, 16, 32, 32, 32, 256};
    return compression >= 0 && compression < 10 ? kLines[compression] : 256;
}

class Reader {
public:
    Reader(const std::filesystem::path& file, uint64_t size) : in_(file, std::ios::binary), name_(file.string()), size_(size)
    {
        if (!in_)
            throw input_error(name_, ": cannot read the file");
    }

    uint64_t position() { return static_cast<uint64_t>(in_.tellg()); }
    uint64_t remaining() { return size_ - std::min(size_, position()); }

    [[noreturn]] void fail(const std::string& what) const
    {
        throw input_error(name_, ": not a readable OpenEXR file: ", what);
    }

    void read(void* out, size_t n, const char* what)
    {
        if (!in_.read(static_cast<char*>(out), static_cast<std::streamsize>(n)))
            fail(std::string("the file ends inside the header (") + what + ")");
    }

    int32_t i32(const char* what)
    {
        unsigned char b[4];
        read(b, 4, what);
        return static_cast<int32_t>(uint32_t(b[0]) | uint32_t(b[1]) << 8 | uint32_t(b[2]) << 16 | uint32_t(b[3]) << 24);
    }

    // A null-terminated name of at most 255 characters (OpenEXR's long-name limit).
    std::string name(const char* what)
    {
        std::string s;
        for (;;) {
            char c;
            read(&c, 1, what);
            if (c == '\0')
                return s;
            if (s.size() == 255)
                fail(std::string(what) + " longer than 255 characters");
            s += c;
        }
    }

    void skip(uint64_t n) { in_.seekg(static_cast<std::streamoff>(n), std::ios::cur); }

private:
    std::ifstream in_;
    std::string name_;
    uint64_t size_;
};

// The bytes OpenEXR reads for an attribute of a fixed-size type, whatever size the file
// states; 0 for the other types.
uint64_t fixed_size(const std::string& type)
{
    static const std::pair<const char*, uint64_t> kTypes[] = {
        {"box2i", 16}, {"box2f", 16},    {"chromaticities", 32}, {"compression", 1}, {"double", 8},
        {"envmap", 1}, {"float", 4},     {"int", 4},             {"keycode", 28},    {"lineOrder", 1},
        {"m33f", 36},  {"m33d", 72},     {"m44f", 64},           {"m44d", 128},      {"rational", 8},
        {"tiledesc", 9}, {"timecode", 8}, {"v2i", 8},            {"v2f", 8},         {"v2d", 16},
        {"v3i", 12},   {"v3f", 12},      {"v3d", 24},            {"deepImageState", 1}};
    for (const auto& [name, bytes] : kTypes)
        if (type == name)
            return bytes;
    return 0;
}

// Reads one header's attributes up to the null byte that ends it. OpenEXR does not skip
// an attribute by its stated size: it reads what the type needs (a fixed size, or
// channels until an empty name), so a stated size that disagrees would make OpenEXR read
// the following bytes as other attributes than these. Such a header is refused, and so
// every attribute here starts where OpenEXR's does.
Part read_part(Reader& r, const std::string& first_name)
{
    Part p;
    std::string name = first_name;
    while (!name.empty()) {
        const std::string type = r.name("attribute type");
        const int32_t size = r.i32("attribute size");
        const std::string what = "attribute \"" + name + "\" (" + type + ")";
        if (size < 0 || static_cast<uint64_t>(size) > r.remaining())
            r.fail(what + " claims " + std::to_string(size) + " bytes, but only " + std::to_string(r.remaining()) +
                   " follow");
        const uint64_t end = r.position() + static_cast<uint64_t>(size);
        const uint64_t fixed = fixed_size(type);
        if (fixed != 0 && static_cast<uint64_t>(size) != fixed)
            r.fail(what + " states " + std::to_string(size) + " bytes, expected " + std::to_string(fixed));
        if (type == "idmanifest")
            r.fail(what + ": compressed ID manifests are not read here");
        if (name == "dataWindow" && type == "box2i") {
            p.has_window = true;
            p.x0 = r.i32("dataWindow");
            p.y0 = r.i32("dataWindow");
            p.x1 = r.i32("dataWindow");
            p.y1 = r.i32("dataWindow");
        } else if (name == "compression" && type == "compression") {
            unsigned char c;
            r.read(&c, 1, "compression");
            p.compression = c;
        } else if (name == "tiles" && type == "tiledesc") {
            p.has_tiles = true;
            p.tile_x = static_cast<uint32_t>(r.i32("tiles"));
            p.tile_y = static_cast<uint32_t>(r.i32("tiles"));
        } else if (name == "chunkCount" && type == "int") {
            p.chunk_count = r.i32("chunkCount");
        } else if (name == "type" && type == "string" && size <= 64) {
            p.type.resize(static_cast<size_t>(size));
            r.read(p.type.data(), p.type.size(), "type");
        } else if (type == "chlist") {
            // Entries until an empty name: name, pixel type (4), pLinear (1), reserved (3),
            // x and y sampling (8). They must fill the stated size exactly.
            int channels = 0;
            for (;;) {
                const std::string channel = r.name("channel name");
                if (channel.empty())
                    break;
                if (r.position() + 16 > end)
                    r.fail(what + ": channel \"" + channel + "\" runs past the attribute's stated size");
                r.skip(16);
                ++channels;
            }
            if (name == "channels")
                p.channels = channels;
        } else if (type == "preview") {
            // Width and height (uint32), then 4 bytes a pixel, allocated from the two.
            const uint64_t w = static_cast<uint32_t>(r.i32("preview"));
            const uint64_t h = static_cast<uint32_t>(r.i32("preview"));
            if (8 + w * h * 4 != static_cast<uint64_t>(size))
                r.fail(what + " is " + std::to_string(w) + "x" + std::to_string(h) + ", which does not match its " +
                       std::to_string(size) + " bytes");
        } else if (type == "stringvector") {
            // Strings of int32 length, read while within the stated size.
            while (r.position() < end) {
                const int32_t length = r.i32("string length");
                if (length < 0 || r.position() + static_cast<uint64_t>(length) > end)
                    r.fail(what + ": a string of " + std::to_string(length) + " bytes runs past its stated size");
                r.skip(static_cast<uint64_t>(length));
            }
        } else if (type == "floatvector" && size % 4 != 0) {
            r.fail(what + ": " + std::to_string(size) + " bytes is not a whole number of floats");
        }
        // The rest: fixed-size values, strings and opaque values read by the stated size.
        if (r.position() > end)
            r.fail(what + " is longer than its stated size");
        if (type == "chlist" && r.position() != end)
            r.fail(what + "'s channels end before its stated size");
        r.skip(end - r.position());
        name = r.name("attribute name");
    }
    return p;
}

} // namespace

ExrClaim inspect_exr_header(const std::filesystem::path& file, int max_side)
{
    std::error_code ec;
    const uint64_t size = std::filesystem::file_size(file, ec);
    if (ec)
        throw input_error(file.string(), ": cannot read the file (", ec.message(), ")");
    Reader r(file, size);
    unsigned char magic[4];
    r.read(magic, 4, "magic number");
    if (std::memcmp(magic, "\x76\x2f\x31\x01", 4) != 0)
        r.fail("no OpenEXR magic number");
    const uint32_t version = static_cast<uint32_t>(r.i32("version"));
    ExrClaim claim;
    claim.tiled = (version & 0x200) != 0;
    claim.deep = (version & 0x800) != 0;
    const bool multipart = (version & 0x1000) != 0;

    std::vector<Part> parts;
    for (;;) {
        const std::string first = r.name("attribute name");
        if (first.empty()) {
            if (parts.empty())
                r.fail("the header has no attributes");
            break; // a multi-part file's empty header ends the list
        }
        parts.push_back(read_part(r, first));
        if (!multipart)
            break;
    }

    uint64_t chunks = 0; // the offset tables' entries, 8 bytes each in the file
    for (const Part& p : parts) {
        if (!p.has_window)
            r.fail("a header has no dataWindow");
        const int64_t w = p.x1 - p.x0 + 1, h = p.y1 - p.y0 + 1;
        if (w < 1 || h < 1 || w > max_side || h > max_side)
            throw input_error(file.string(), ": the image is ", w, "x", h, ", expected 1 to ", max_side,
                              " pixels a side");
        const bool tiled = multipart ? p.type.find("tile") != std::string::npos : claim.tiled;
        uint64_t count = 0;
        if (tiled) {
            if (!p.has_tiles || p.tile_x == 0 || p.tile_y == 0)
                r.fail("a tiled part without a valid tile size");
            // OpenEXR allocates a tile's buffers by the tile size before it reads a tile.
            const uint64_t tile_bytes = uint64_t(p.tile_x) * p.tile_y * std::max(p.channels, 1) * 4;
            if (p.tile_x > uint64_t(max_side) || p.tile_y > uint64_t(max_side) || tile_bytes > kMaxTileBytes)
                throw input_error(file.string(), ": tiles of ", p.tile_x, "x", p.tile_y, " pixels and ",
                                  p.channels, " channels (", tile_bytes >> 20, " MiB a tile), expected at most ",
                                  max_side, " pixels a side and ", kMaxTileBytes >> 20, " MiB a tile");
            // The full-resolution level alone; mipmap levels only add to it.
            count = ((static_cast<uint64_t>(w) + p.tile_x - 1) / p.tile_x) *
                    ((static_cast<uint64_t>(h) + p.tile_y - 1) / p.tile_y);
        } else {
            const uint64_t lines = static_cast<uint64_t>(lines_per_chunk(p.compression));
            count = (static_cast<uint64_t>(h) + lines - 1) / lines;
        }
        if (p.chunk_count >= 0)
            count = std::max(count, static_cast<uint64_t>(p.chunk_count));
        else if (multipart)
            r.fail("a part of a multi-part file has no chunkCount");
        chunks += count;
    }
    if (chunks > r.remaining() / 8)
        throw input_error(file.string(), ": not a readable OpenEXR file: its header implies ", chunks,
                          " chunks, but the ", r.remaining(), " bytes after it cannot hold their offsets "
                          "(truncated or corrupt file)");

    claim.parts = static_cast<int>(parts.size());
    claim.width = static_cast<int>(parts[0].x1 - parts[0].x0 + 1);
    claim.height = static_cast<int>(parts[0].y1 - parts[0].y0 + 1);
    claim.channels = parts[0].channels;
    return claim;
}

} // namespace clshade
