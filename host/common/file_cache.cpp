#include "host/common/file_cache.h"

#include <algorithm>
#include <atomic>
#include <cctype>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

#include <fcntl.h>
#include <isa-l/crc64.h>
#include <sys/stat.h>
#include <unistd.h>

#include "host/common/fnv1a.h"

namespace clshade {
namespace {

// A temporary file this old is one that a killed process left.
constexpr auto kStaleTemporary = std::chrono::hours(1);

// An entry's file name: 16 hex digits and ".bin" (FileCache::entry).
bool is_entry_name(const std::string& name)
{
    return name.size() == 20 && name.compare(16, 4, ".bin") == 0 &&
           std::all_of(name.begin(), name.begin() + 16, [](char c) { return std::isxdigit(c) != 0; });
}

// A temporary file's name: an entry's name and ".tmp.HOST.PID.SERIAL" (FileCache::store).
bool is_temporary_name(const std::string& name)
{
    return name.size() > 25 && name.compare(20, 5, ".tmp.") == 0 && is_entry_name(name.substr(0, 20));
}

// CRC-64 (ECMA, as xz): ISA-L's runs at memory speed, so a 100 MB texture entry is checked
// in milliseconds.
uint64_t checksum(const unsigned char* data, size_t bytes) { return crc64_ecma_refl(0, data, bytes); }

} // namespace

std::filesystem::path cache_root()
{
    if (const char* dir = std::getenv("CLSHADE_CACHE_DIR"); dir && *dir)
        return std::strcmp(dir, "off") == 0 ? std::filesystem::path() : std::filesystem::path(dir);
    if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg && *xdg)
        return std::filesystem::path(xdg) / "clshade";
    if (const char* home = std::getenv("HOME"); home && *home)
        return std::filesystem::path(home) / ".cache" / "clshade";
    return {};
}

std::filesystem::path FileCache::entry(const std::string& key) const
{
    char name[32];
    std::snprintf(name, sizeof name, "%016llx.bin", static_cast<unsigned long long>(fnv1a(key)));
    return folder_ / name;
}

std::optional<std::vector<unsigned char>> FileCache::find(const std::string& key) const
{
    std::vector<unsigned char> value;
    if (!find_into(key, [&value](size_t bytes) {
            value.resize(bytes);
            return value.data();
        }))
        return std::nullopt;
    return value;
}

bool FileCache::find_into(const std::string& key, const std::function<unsigned char*(size_t)>& place) const
{
    if (!on())
        return false;
    const std::filesystem::path file = entry(key);
    std::error_code ec;
    const uintmax_t file_bytes = std::filesystem::file_size(file, ec);
    std::ifstream in(file, std::ios::binary);
    std::string header;
    if (ec || !in || !std::getline(in, header) || header.size() > 128)
        return false;
    std::istringstream fields(header.substr(std::min(header.size(), magic_.size())));
    size_t key_bytes = 0, value_bytes = 0;
    uint64_t sum = 0;
    // The sizes must add up to the file's before anything is allocated for them.
    if (header.rfind(magic_ + " ", 0) != 0 || !(fields >> key_bytes >> value_bytes >> sum) ||
        key_bytes != key.size() || value_bytes > file_bytes ||
        header.size() + 1 + key_bytes + value_bytes != file_bytes || value_bytes == 0)
        return false;
    std::string stored(key_bytes, '\0');
    if (!in.read(stored.data(), static_cast<std::streamsize>(key_bytes)) || stored != key)
        return false;
    unsigned char* value = place(value_bytes);
    if (value == nullptr || !in.read(reinterpret_cast<char*>(value), static_cast<std::streamsize>(value_bytes)) ||
        in.peek() != std::char_traits<char>::eof() || checksum(value, value_bytes) != sum)
        return false;
    // The modification time marks the entry as used now: trim() removes the least recently
    // used first. UTIME_NOW needs only write access to the file (another user's entry in a
    // shared folder it may write); where it has none, the entry keeps its time.
    const timespec times[2] = {{0, UTIME_OMIT}, {0, UTIME_NOW}};
    utimensat(AT_FDCWD, file.c_str(), times, 0);
    return true;
}

bool FileCache::store(const std::string& key, const std::vector<Part>& parts) const
{
    size_t bytes = 0;
    uint64_t sum = 0;
    for (const Part& p : parts) {
        bytes += p.bytes;
        sum = crc64_ecma_refl(sum, static_cast<const unsigned char*>(p.data), p.bytes);
    }
    if (!on() || bytes == 0)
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
        out << magic_ << ' ' << key.size() << ' ' << bytes << ' ' << sum << '\n';
        out.write(key.data(), static_cast<std::streamsize>(key.size()));
        for (const Part& p : parts)
            out.write(static_cast<const char*>(p.data), static_cast<std::streamsize>(p.bytes));
        out.close();
        if (!out) {
            std::filesystem::remove(temporary, ec);
            return false;
        }
    }
    std::filesystem::rename(temporary, file, ec);
    if (ec) {
        std::filesystem::remove(temporary, ec);
        return false;
    }
    trim(file);
    return true;
}

void FileCache::trim(const std::filesystem::path& keep) const
{
    struct Entry {
        std::filesystem::file_time_type used;
        uintmax_t bytes;
        std::filesystem::path file;
    };
    std::vector<Entry> entries;
    uintmax_t total = 0;
    const auto now = std::filesystem::file_time_type::clock::now();
    std::error_code ec;
    for (auto it = std::filesystem::directory_iterator(folder_, ec); !ec && it != std::filesystem::directory_iterator();
         it.increment(ec)) {
        const std::filesystem::path& path = it->path();
        const std::string name = path.filename().string();
        const bool entry = is_entry_name(name), temporary = is_temporary_name(name);
        if (!entry && !temporary)
            continue; // not the cache's
        std::error_code stat_ec;
        const auto used = std::filesystem::last_write_time(path, stat_ec);
        if (stat_ec)
            continue; // gone meanwhile
        if (temporary) {
            if (now - used > kStaleTemporary)
                std::filesystem::remove(path, stat_ec);
            continue;
        }
        const uintmax_t bytes = std::filesystem::file_size(path, stat_ec);
        if (stat_ec)
            continue;
        total += bytes;
        if (path != keep)
            entries.push_back({used, bytes, path});
    }
    std::sort(entries.begin(), entries.end(), [](const Entry& a, const Entry& b) { return a.used < b.used; });
    for (const Entry& e : entries) {
        if (total <= max_bytes_)
            break;
        std::error_code remove_ec;
        std::filesystem::remove(e.file, remove_ec); // false without error: another process removed it
        if (!remove_ec)
            total -= e.bytes;
    }
}

} // namespace clshade
