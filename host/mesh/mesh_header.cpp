#include "host/mesh/mesh_header.h"

#include <algorithm>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>

#include "host/common/errors.h"
#include "host/common/file_names.h"

namespace clshade {
namespace {


// Bytes of one value of a PLY scalar type, 0 when the name is not a PLY type.
uint64_t ply_type_bytes(const std::string& type)
{
    static const std::pair<const char*, uint64_t> kTypes[] = {
        {"char", 1},  {"uchar", 1},   {"int8", 1},   {"uint8", 1},  {"short", 2}, {"ushort", 2},
        {"int16", 2}, {"uint16", 2},  {"int", 4},    {"uint", 4},   {"int32", 4}, {"uint32", 4},
        {"float", 4}, {"float32", 4}, {"double", 8}, {"float64", 8}};
    for (const auto& [name, bytes] : kTypes)
        if (type == name)
            return bytes;
    return 0;
}

// The claim of a PLY header: each element needs at least (per item) its scalar
// properties' bytes and each list's count (binary), or two characters per value (ASCII).
//
// OpenMesh's PLY header reader reads tokens with >> and loops until it sees "end_header",
// checking only for a bad stream: a value that does not parse (a version that is not a
// number, a count above 2^32 - 1) or a header cut short makes it loop for ever, and a
// property before any element indexes an empty list. The same reads are made here, and
// the header refused where OpenMesh's would go wrong.
MeshFileClaim inspect_ply(std::ifstream& in, const std::string& file, uint64_t file_bytes)
{
    MeshFileClaim claim;
    claim.file_bytes = file_bytes;
    auto malformed = [&](const std::string& what) { throw input_error(file, ": malformed PLY header: ", what); };
    std::string line, keyword, format;
    std::getline(in, line); // "ply", checked by the caller
    float version = 0;
    in >> keyword >> format >> version;
    if (in.fail() || keyword != "format")
        malformed("expected \"format ascii|binary_little_endian|binary_big_endian 1.0\" after \"ply\"");
    if (format != "ascii" && format != "binary_little_endian" && format != "binary_big_endian")
        return claim; // OpenMesh refuses it
    const bool binary = format != "ascii";
    uint64_t minimum = 0;    // bytes the claimed elements need at least
    uint64_t item_bytes = 0; // per item of the element being declared
    uint64_t item_count = 0;
    bool have_element = false;
    auto close_element = [&]() {
        if (item_count > 0 && item_bytes > 0 && item_count > (UINT64_MAX - minimum) / item_bytes)
            minimum = UINT64_MAX;
        else
            minimum += item_count * item_bytes;
        item_bytes = item_count = 0;
    };
    in >> keyword;
    while (keyword != "end_header") {
        if (in.fail())
            malformed("it ends before \"end_header\", or a value in it does not parse");
        if (keyword == "comment") {
            std::getline(in, line);
        } else if (keyword == "element") {
            close_element();
            std::string name;
            unsigned int count = 0; // as OpenMesh reads it
            in >> name >> count;
            if (in.fail())
                malformed("element \"" + name.substr(0, 40) + "\": expected a count from 0 to 4294967295");
            item_count = count;
            have_element = true;
            if (name == "vertex")
                claim.vertices = count;
            else if (name == "face")
                claim.faces = count;
        } else if (keyword == "property") {
            if (!have_element)
                malformed("a property before any element");
            std::string first, second;
            in >> first;
            if (first == "list") {
                std::string entry_type, name;
                in >> second >> entry_type >> name;
                item_bytes += binary ? std::max<uint64_t>(ply_type_bytes(second), 1) : 2;
            } else {
                in >> second; // "TYPE NAME" or "NAME TYPE": OpenMesh takes either
                const uint64_t bytes = std::max(ply_type_bytes(first), ply_type_bytes(second));
                item_bytes += binary ? std::max<uint64_t>(bytes, 1) : 2;
            }
        }
        in >> keyword;
    }
    close_element();
    const std::streamoff header = in.tellg();
    const uint64_t data = header > 0 ? file_bytes - std::min<uint64_t>(file_bytes, header + 1) : 0;
    // An ASCII file may omit the last separator.
    if (minimum > data + 1)
        throw input_error(file, ": PLY header claims ", claim.vertices, " vertices and ", claim.faces,
                          " faces, which need at least ", minimum, " bytes, but only ", data,
                          " bytes follow the header (truncated or corrupt file)");
    claim.counted = true;
    return claim;
}

// The claim of an OFF file, as OpenMesh reads it: a first line "[ST][C][N][4][n]OFF
// [BINARY]", then the counts "vertices faces edges": as text, or for BINARY three
// little-endian uint32. Text vertices take at least 6 characters and faces 2. A binary
// file is walked face by face: OpenMesh's face loop does not stop at the end of the file,
// and grows a list by each face's claimed vertex count (up to 2^32 - 1) before it reads
// them, so a face that claims more than the file holds is refused here.
// The first line of an OFF file: which optional fields each vertex and face carries.
struct OffHeader {
    bool off = false; // [ST][C][N]OFF; 4OFF, nOFF or anything else: OpenMesh refuses it
    bool binary = false;
    bool texcoords = false;
    bool colours = false;
    bool normals = false;
};

OffHeader read_off_header(std::ifstream& in)
{
    OffHeader h;
    std::string first;
    std::getline(in, first);
    h.texcoords = first.compare(0, 2, "ST") == 0;
    size_t i = h.texcoords ? 2 : 0;
    h.colours = i < first.size() && first[i] == 'C';
    i += h.colours ? 1 : 0;
    h.normals = i < first.size() && first[i] == 'N';
    i += h.normals ? 1 : 0;
    h.off = first.compare(i, 3, "OFF") == 0;
    h.binary = h.off && first.size() >= i + 10 && first.compare(i + 4, 6, "BINARY") == 0;
    return h;
}

// Bytes of the file after the stream's position.
uint64_t bytes_after(std::ifstream& in, uint64_t file_bytes)
{
    const std::streamoff at = in.tellg();
    return at < 0 ? uint64_t(0) : file_bytes - std::min<uint64_t>(file_bytes, static_cast<uint64_t>(at));
}

[[noreturn]] void malformed_off(const std::string& file, const std::string& what)
{
    throw input_error(file, ": malformed OFF file: ", what);
}

// The counts OpenMesh's read_ascii reads after the first line, with its types.
void read_off_counts(std::ifstream& in, const std::string& file, unsigned& vertices, unsigned& faces)
{
    unsigned edges = 0;
    in >> vertices >> faces >> edges;
    if (in.fail())
        malformed_off(file, "expected \"VERTICES FACES EDGES\" (whole numbers) on the line after \"OFF\"");
}

MeshFileClaim inspect_off(std::ifstream& in, const std::string& file, uint64_t file_bytes)
{
    MeshFileClaim claim;
    claim.file_bytes = file_bytes;
    const OffHeader header = read_off_header(in);
    if (!header.off)
        return claim;
    if (!header.binary) {
        unsigned vertices = 0, faces = 0;
        read_off_counts(in, file, vertices, faces);
        auto remaining = [&] { return bytes_after(in, file_bytes); };
        claim.vertices = vertices;
        claim.faces = faces;
        const long double minimum = 6.0L * claim.vertices + 2.0L * claim.faces;
        if (minimum > static_cast<long double>(remaining()) + 1)
            throw input_error(file, ": OFF header claims ", claim.vertices, " vertices and ", claim.faces,
                              " faces, which need at least ", static_cast<uint64_t>(minimum), " bytes, but only ",
                              remaining(), " bytes follow the header (truncated or corrupt file)");
        claim.counted = true;
        return claim;
    }

    auto u32 = [&](uint64_t& value) {
        unsigned char b[4];
        if (!in.read(reinterpret_cast<char*>(b), 4))
            return false;
        value = uint64_t(b[0]) | uint64_t(b[1]) << 8 | uint64_t(b[2]) << 16 | uint64_t(b[3]) << 24;
        return true;
    };
    uint64_t edges = 0;
    if (!u32(claim.vertices) || !u32(claim.faces) || !u32(edges))
        throw input_error(file, ": binary OFF: the file ends inside the counts, expected three uint32");
    // Position, then normal, colour (three ints) and texture coordinate, as declared.
    const uint64_t vertex_bytes =
        12 + (header.normals ? 12 : 0) + (header.colours ? 12 : 0) + (header.texcoords ? 8 : 0);
    uint64_t at = static_cast<uint64_t>(in.tellg());
    auto truncated = [&](const std::string& what) {
        throw input_error(file, ": binary OFF claims ", claim.vertices, " vertices and ", claim.faces, " faces, but ",
                          what, " (truncated or corrupt file)");
    };
    if (claim.vertices * vertex_bytes > file_bytes - std::min(file_bytes, at))
        truncated("the vertices need more bytes than the file has");
    at += claim.vertices * vertex_bytes;
    if (claim.faces * 4 > file_bytes - std::min(file_bytes, at))
        truncated("the faces need more bytes than the file has");
    in.seekg(static_cast<std::streamoff>(at));
    for (uint64_t f = 0; f < claim.faces; ++f) {
        uint64_t k = 0;
        if (!u32(k))
            truncated("the file ends at face " + std::to_string(f));
        at += 4;
        if (k * 4 > file_bytes - std::min(file_bytes, at))
            truncated("face " + std::to_string(f) + " claims " + std::to_string(k) +
                      " vertices, more than the rest of the file holds");
        at += k * 4;
        in.seekg(static_cast<std::streamoff>(at));
    }
    claim.counted = true;
    return claim;
}

// A binary STL is 80 bytes, a uint32 triangle count and 50 bytes a triangle. OpenMesh
// takes the file as binary when the sizes agree; otherwise the count is not trusted.
MeshFileClaim inspect_stl(std::ifstream& in, uint64_t file_bytes)
{
    MeshFileClaim claim;
    claim.file_bytes = file_bytes;
    unsigned char head[84];
    if (file_bytes < 84 || !in.read(reinterpret_cast<char*>(head), 84))
        return claim;
    const uint64_t n =
        uint64_t(head[80]) | uint64_t(head[81]) << 8 | uint64_t(head[82]) << 16 | uint64_t(head[83]) << 24;
    if (84 + 50 * n == file_bytes) {
        claim.counted = true;
        claim.faces = n;
        claim.vertices = 3 * n;
    }
    return claim;
}

} // namespace

MeshFileClaim inspect_mesh_header(const std::filesystem::path& file)
{
    const std::string name = file.string();
    std::error_code ec;
    const uint64_t file_bytes = std::filesystem::file_size(file, ec);
    if (ec)
        throw input_error(name, ": cannot open mesh file (", ec.message(), ")");
    std::ifstream in(file, std::ios::binary);
    if (!in)
        throw input_error(name, ": cannot read mesh file");
    const std::string ext = lower_ascii(file.extension().string());
    MeshFileClaim claim;
    claim.file_bytes = file_bytes;
    if (ext == ".ply") {
        // OpenMesh takes the file as PLY when its first line, trimmed, is "ply" or "PLY".
        std::string first;
        std::getline(in, first);
        const size_t b = first.find_first_not_of(" \t\r"), e = first.find_last_not_of(" \t\r");
        first = b == std::string::npos ? "" : first.substr(b, e - b + 1);
        in.seekg(0);
        if (first == "ply" || first == "PLY")
            claim = inspect_ply(in, name, file_bytes);
    } else if (ext == ".off") {
        claim = inspect_off(in, name, file_bytes);
    } else if (ext == ".stl") {
        claim = inspect_stl(in, file_bytes);
    }
    if (claim.counted) {
        // Saturating: a claim this large is refused by any memory limit.
        const long double bytes = static_cast<long double>(claim.vertices) * kMeshBytesPerVertex +
                                  static_cast<long double>(claim.faces) * kMeshBytesPerFace;
        claim.estimated_bytes = bytes > 1.8e19L ? UINT64_MAX : static_cast<uint64_t>(bytes);
    } else {
        claim.estimated_bytes =
            file_bytes > UINT64_MAX / kMeshBytesPerFileByte ? UINT64_MAX : file_bytes * kMeshBytesPerFileByte;
    }
    return claim;
}

void check_mesh_size(const std::filesystem::path& file, size_t max_bytes)
{
    const MeshFileClaim claim = inspect_mesh_header(file);
    if (claim.estimated_bytes <= max_bytes)
        return;
    if (claim.counted)
        throw input_error(file.string(), ": loading ", claim.vertices, " vertices and ", claim.faces,
                          " faces needs about ", claim.estimated_bytes >> 20, " MiB, more than the memory limit of ",
                          max_bytes >> 20, " MiB (--max-memory)");
    throw input_error(file.string(), ": loading a ", claim.file_bytes >> 20, " MiB mesh file needs up to about ",
                      claim.estimated_bytes >> 20, " MiB, more than the memory limit of ", max_bytes >> 20,
                      " MiB (--max-memory)");
}

} // namespace clshade
