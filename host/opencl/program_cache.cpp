#include "host/opencl/program_cache.h"

#include <atomic>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

#include <unistd.h>

namespace clshade {
namespace {

constexpr const char* kMagic = "clshade program 1";

// FNV-1a, 64 bits: the entry's file name (from the key) and its binary's checksum.
template <typename Bytes>
uint64_t fnv1a(const Bytes& bytes)
{
    uint64_t h = 14695981039346656037ull;
    for (unsigned char c : bytes) {
        h ^= c;
        h *= 1099511628211ull;
    }
    return h;
}

} // namespace

ProgramCache::ProgramCache()
{
    std::filesystem::path top;
    if (const char* dir = std::getenv("CLSHADE_CACHE_DIR"); dir && *dir) {
        if (std::strcmp(dir, "off") == 0)
            return;
        top = dir;
    } else if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg && *xdg) {
        top = std::filesystem::path(xdg) / "clshade";
    } else if (const char* home = std::getenv("HOME"); home && *home) {
        top = std::filesystem::path(home) / ".cache" / "clshade";
    } else {
        return;
    }
    folder_ = top / "programs";
}

std::string ProgramCache::key(const std::string& driver, const std::string& options, const std::string& source)
{
    std::string k;
    k.reserve(driver.size() + options.size() + source.size() + 64);
    k += "driver: " + driver + "\noptions: " + options + "\nsource bytes: " + std::to_string(source.size()) + "\n";
    k += source;
    return k;
}

std::filesystem::path ProgramCache::entry(const std::string& key) const
{
    char name[32];
    std::snprintf(name, sizeof name, "%016llx.bin", static_cast<unsigned long long>(fnv1a(key)));
    return folder_ / name;
}

std::optional<std::vector<unsigned char>> ProgramCache::find(const std::string& key) const
{
    if (!on())
        return std::nullopt;
    const std::filesystem::path file = entry(key);
    std::error_code ec;
    const uintmax_t file_bytes = std::filesystem::file_size(file, ec);
    std::ifstream in(file, std::ios::binary);
    std::string header;
    if (ec || !in || !std::getline(in, header) || header.size() > 128)
        return std::nullopt;
    std::istringstream fields(header.substr(std::min(header.size(), std::strlen(kMagic))));
    size_t key_bytes = 0, binary_bytes = 0;
    uint64_t checksum = 0;
    // The sizes must add up to the file's before anything is allocated for them.
    if (header.rfind(kMagic, 0) != 0 || !(fields >> key_bytes >> binary_bytes >> checksum) ||
        key_bytes != key.size() || binary_bytes > file_bytes ||
        header.size() + 1 + key_bytes + binary_bytes != file_bytes)
        return std::nullopt;
    std::string stored(key_bytes, '\0');
    std::vector<unsigned char> binary(binary_bytes);
    if (!in.read(stored.data(), static_cast<std::streamsize>(key_bytes)) || stored != key ||
        !in.read(reinterpret_cast<char*>(binary.data()), static_cast<std::streamsize>(binary_bytes)) ||
        in.peek() != std::char_traits<char>::eof() || binary.empty() || fnv1a(binary) != checksum)
        return std::nullopt;
    return binary;
}

bool ProgramCache::store(const std::string& key, const std::vector<unsigned char>& binary) const
{
    if (!on() || binary.empty())
        return false;
    static std::atomic<unsigned> serial{0};
    std::error_code ec;
    std::filesystem::create_directories(folder_, ec);
    const std::filesystem::path file = entry(key);
    std::filesystem::path temporary = file;
    // Unique among the processes of every machine sharing the folder (a home on NFS).
    char host[256] = "host";
    gethostname(host, sizeof host - 1);
    temporary += ".tmp." + std::string(host) + "." + std::to_string(getpid()) + "." + std::to_string(serial++);
    {
        std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
        out << kMagic << ' ' << key.size() << ' ' << binary.size() << ' ' << fnv1a(binary) << '\n';
        out.write(key.data(), static_cast<std::streamsize>(key.size()));
        out.write(reinterpret_cast<const char*>(binary.data()), static_cast<std::streamsize>(binary.size()));
        out.close();
        if (!out) {
            std::filesystem::remove(temporary, ec);
            return false;
        }
    }
    std::filesystem::rename(temporary, file, ec);
    if (!ec)
        return true;
    std::filesystem::remove(temporary, ec);
    return false;
}

} // namespace clshade
