// libclshade_oiio.so: what clshade reads and writes through OpenImageIO (host/image/oiio_module.h).
#include "host/image/oiio_module.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <vector>

#include <OpenImageIO/imageio.h>

#include "host/common/errors.h"
#include "host/gbuffer/exr_header.h"

namespace clshade {
namespace {

// The G-buffer's file channels, in file order; the tangent channels follow when the
// G-buffer has tangent planes.
const char* const kChannels[] = {"P.X", "P.Y", "P.Z", "N.X", "N.Y", "N.Z", "UV.U", "UV.V",
                                 "A", "material", "T.X", "T.Y", "T.Z", "T.W"};
constexpr int kBaseChannels = 10;
constexpr int kTangentChannels = 4;

ImageReadResult read_image(const std::string& file, ReadAs as, const std::function<void(const ImageFile&)>& check,
                           ImageFile& out)
{
    // Straight alpha, as stored: OpenImageIO would otherwise premultiply PNG and TIFF
    // colours by alpha.
    OIIO::ImageSpec config;
    config.attribute("oiio:UnassociatedAlpha", 1);
    auto in = OIIO::ImageInput::open(file, &config);
    if (!in)
        return {ImageReadResult::OpenFailed, OIIO::geterror()};
    const OIIO::ImageSpec& spec = in->spec();
    out.width = spec.width;
    out.height = spec.height;
    out.channels = spec.nchannels;
    out.eight_bit = spec.format == OIIO::TypeDesc::UINT8;
    if (check)
        check(out);
    const size_t n = static_cast<size_t>(spec.width) * spec.height * spec.nchannels;
    const bool bytes = as == ReadAs::Bytes || (as == ReadAs::Native && out.eight_bit);
    bool ok;
    if (bytes) {
        out.bytes.resize(n);
        ok = in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::UINT8, out.bytes.data());
    } else {
        out.floats.resize(n);
        ok = in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, out.floats.data());
    }
    if (!ok)
        return {ImageReadResult::ReadFailed, in->geterror()};
    return {};
}

void write_gbuffer(const GBuffer& g, const std::filesystem::path& temporary, const std::filesystem::path& file)
{
    const bool tangents = g.has_tangents();
    const int channel_count = kBaseChannels + (tangents ? kTangentChannels : 0);
    std::vector<float> pixels(static_cast<size_t>(g.width) * g.height * channel_count);
    for (int y = 0; y < g.height; ++y)
        for (int x = 0; x < g.width; ++x) {
            size_t i = g.index(x, y);
            float* o = &pixels[(static_cast<size_t>(y) * g.width + x) * channel_count];
            bool covered = g.covered(i);
            const float values[kBaseChannels] = {g.px[i], g.py[i], g.pz[i], g.nx[i], g.ny[i], g.nz[i],
                                                 g.u[i], g.v[i], covered ? 1.0f : 0.0f,
                                                 covered ? static_cast<float>(g.material[i]) : 0.0f};
            std::copy(values, values + kBaseChannels, o);
            if (tangents) {
                o[kBaseChannels] = g.tx[i], o[kBaseChannels + 1] = g.ty[i];
                o[kBaseChannels + 2] = g.tz[i], o[kBaseChannels + 3] = g.tw[i];
            }
        }
    auto out = OIIO::ImageOutput::create(temporary.string());
    if (!out)
        throw input_error(file.string(), ": cannot create an EXR writer: ", OIIO::geterror());
    OIIO::ImageSpec spec(g.width, g.height, channel_count, OIIO::TypeDesc::FLOAT);
    spec.channelnames.assign(kChannels, kChannels + channel_count);
    spec.alpha_channel = -1; // A is coverage, kept as data
    spec.attribute("compression", "zip");
    bool ok = out->open(temporary.string(), spec) &&
              out->write_image(OIIO::TypeDesc::FLOAT, pixels.data());
    std::string error = ok ? "" : out->geterror();
    ok = out->close() && ok;
    if (!ok) {
        std::error_code ec;
        std::filesystem::remove(temporary, ec);
        throw input_error(file.string(), ": cannot write the G-buffer: ", error);
    }
}

GBuffer read_gbuffer(const std::filesystem::path& file, size_t max_bytes)
{
    std::error_code ec;
    if (!std::filesystem::is_regular_file(file, ec))
        throw input_error(file.string(), ": cannot open G-buffer file (",
                          std::filesystem::exists(file, ec) ? "not a regular file" : "no such file", ")");
    // OpenEXR allocates what the header claims before reading: check the claims first.
    inspect_exr_header(file, 32768);
    auto in = OIIO::ImageInput::open(file.string());
    if (!in)
        throw input_error(file.string(), ": cannot read the G-buffer: ", OIIO::geterror());
    const OIIO::ImageSpec spec = in->spec();
    if (spec.width <= 0 || spec.height <= 0 || spec.width > 32768 || spec.height > 32768)
        throw input_error(file.string(), ": G-buffer is ", spec.width, "x", spec.height,
                          ", expected 1 to 32768 pixels a side");
    std::map<std::string, int> where;
    for (int c = 0; c < spec.nchannels; ++c)
        where[spec.channel_name(c)] = c;
    for (const char* required : {"P.X", "P.Y", "P.Z", "N.X", "N.Y", "N.Z", "A"})
        if (!where.count(required))
            throw input_error(file.string(), ": the G-buffer has no channel \"", required,
                              "\" (expected P.X P.Y P.Z N.X N.Y N.Z A, and optionally UV.U UV.V material, T.X T.Y T.Z T.W)");
    int tangent_channels = 0;
    for (const char* t : {"T.X", "T.Y", "T.Z", "T.W"})
        tangent_channels += static_cast<int>(where.count(t));
    if (tangent_channels != 0 && tangent_channels != kTangentChannels)
        throw input_error(file.string(), ": the G-buffer has ", tangent_channels,
                          " of the tangent channels T.X T.Y T.Z T.W, expected all four or none");
    const bool tangents = tangent_channels == kTangentChannels;
    GBuffer g;
    g.allocate(spec.width, spec.height, false, max_bytes, tangents);
    // Rows are read a band at a time: one row of a scanline file, one row of tiles of a
    // tiled file (OpenImageIO reads tiled files by tiles only).
    const bool tiled = spec.tile_width > 0;
    const int band = tiled ? std::max(spec.tile_height, 1) : 1;
    const size_t band_bytes = static_cast<size_t>(spec.width) * std::min(band, spec.height) * spec.nchannels * 4;
    if (band_bytes > max_bytes - std::min(max_bytes, GBuffer::bytes_for(spec.width, spec.height, false, tangents)))
        throw input_error(file.string(), ": reading ", spec.nchannels, " channels in bands of ", band,
                          " rows needs ", band_bytes >> 20, " MiB besides the G-buffer, more than the memory "
                          "limit of ", max_bytes >> 20, " MiB (--max-memory)");
    std::vector<float> rows(band_bytes / 4);
    auto channel = [&](const char* name) { return where.count(name) ? where[name] : -1; };
    const int c_px = channel("P.X"), c_py = channel("P.Y"), c_pz = channel("P.Z"), c_nx = channel("N.X"),
              c_ny = channel("N.Y"), c_nz = channel("N.Z"), c_u = channel("UV.U"), c_v = channel("UV.V"),
              c_a = channel("A"), c_m = channel("material"), c_tx = channel("T.X"), c_ty = channel("T.Y"),
              c_tz = channel("T.Z"), c_tw = channel("T.W");
    for (int y0 = 0; y0 < spec.height; y0 += band) {
        const int y1 = std::min(y0 + band, spec.height);
        const bool ok = tiled ? in->read_tiles(0, 0, spec.x, spec.x + spec.width, spec.y + y0, spec.y + y1, spec.z,
                                               spec.z + 1, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, rows.data())
                              : in->read_scanline(spec.y + y0, spec.z, OIIO::TypeDesc::FLOAT, rows.data());
        if (!ok)
            throw input_error(file.string(), ": cannot read row ", y0, " of the G-buffer: ", in->geterror());
        for (int y = y0; y < y1; ++y)
        for (int x = 0; x < spec.width; ++x) {
            const float* p = &rows[(static_cast<size_t>(y - y0) * spec.width + x) * spec.nchannels];
            size_t i = g.index(x, y);
            if (!(p[c_a] >= 0.5f))
                continue; // uncovered (also where A is NaN)
            g.px[i] = p[c_px], g.py[i] = p[c_py], g.pz[i] = p[c_pz];
            g.nx[i] = p[c_nx], g.ny[i] = p[c_ny], g.nz[i] = p[c_nz];
            g.u[i] = c_u >= 0 ? p[c_u] : 0.0f;
            g.v[i] = c_v >= 0 ? p[c_v] : 0.0f;
            if (tangents) {
                g.tx[i] = p[c_tx], g.ty[i] = p[c_ty], g.tz[i] = p[c_tz], g.tw[i] = p[c_tw];
            }
            float m = c_m >= 0 ? p[c_m] : 0.0f;
            if (!(m >= 0 && m < 4294967040.0f && m == std::floor(m)))
                throw input_error(file.string(), ": pixel (", x, ", ", y, "): material ", m,
                                  ", expected a whole number >= 0");
            g.material[i] = static_cast<uint32_t>(m);
        }
    }
    return g;
}

} // namespace
} // namespace clshade

extern "C" __attribute__((visibility("default"))) const clshade::OiioModule* clshade_oiio_module()
{
    static const clshade::OiioModule module{clshade::OiioModule::kAbi, clshade::read_image,
                                            clshade::write_gbuffer, clshade::read_gbuffer};
    return &module;
}
