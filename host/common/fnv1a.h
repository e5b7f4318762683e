// 64-bit FNV-1a over bytes: names and checks (program-cache entries, batch job
// parameters), not a security hash.
#pragma once

#include <cstdint>

namespace clshade {

// `Bytes`: any range of char or unsigned char (std::string, std::vector<unsigned char>).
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

} // namespace clshade
