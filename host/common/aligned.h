// Page-aligned storage for the planes that OpenCL buffers wrap without copying
// (CL_MEM_USE_HOST_PTR is zero-copy on PoCL when the pointer is suitably aligned).
#pragma once

#include <cstddef>
#include <cstdlib>
#include <new>
#include <type_traits>
#include <utility>
#include <vector>

#include <sys/mman.h>

namespace clshade {

template <typename T, std::size_t Alignment = 4096>
struct AlignedAllocator {
    using value_type = T;
    static constexpr std::size_t kHugePage = std::size_t(2) << 20;
    static constexpr std::size_t kHugeFrom = std::size_t(4) << 20;
    template <typename U>
    struct rebind {
        using other = AlignedAllocator<U, Alignment>;
    };
    AlignedAllocator() = default;
    template <typename U>
    AlignedAllocator(const AlignedAllocator<U, Alignment>&) noexcept {}

    T* allocate(std::size_t n)
    {
        // Large planes (an image's, a G-buffer's) are asked for in 2 MiB huge pages: their
        // first touch then costs a page fault per 2 MiB instead of per 4 KiB, the larger
        // part of a first render's rasterization time otherwise. Where transparent huge
        // pages are off, madvise does nothing.
        const bool huge = n * sizeof(T) >= kHugeFrom;
        const std::size_t align = huge ? kHugePage : Alignment;
        std::size_t bytes = (n * sizeof(T) + align - 1) / align * align;
        void* p = std::aligned_alloc(align, bytes == 0 ? align : bytes);
        if (p == nullptr)
            throw std::bad_alloc();
        if (huge)
            madvise(p, bytes, MADV_HUGEPAGE);
        return static_cast<T*>(p);
    }
    void deallocate(T* p, std::size_t) noexcept { std::free(p); }

    friend bool operator==(const AlignedAllocator&, const AlignedAllocator&) { return true; }
    friend bool operator!=(const AlignedAllocator&, const AlignedAllocator&) { return false; }
};

template <typename T>
using AlignedVector = std::vector<T, AlignedAllocator<T>>;

// AlignedAllocator whose value-initialisation writes nothing (resize() leaves new
// elements as the memory had them): for planes whose producer writes every element before
// anything reads one, so that a new plane's pages are not written twice, once by the
// system zeroing them at the first touch and again by resize().
template <typename T>
struct UnwrittenAlignedAllocator : AlignedAllocator<T> {
    template <typename U>
    struct rebind {
        using other = UnwrittenAlignedAllocator<U>;
    };
    UnwrittenAlignedAllocator() = default;
    template <typename U>
    UnwrittenAlignedAllocator(const UnwrittenAlignedAllocator<U>&) noexcept {}

    template <typename U>
    void construct(U* p) noexcept(std::is_nothrow_default_constructible_v<U>)
    {
        ::new (static_cast<void*>(p)) U; // default-initialised: no write for numbers
    }
    template <typename U, typename... Args>
    void construct(U* p, Args&&... args) noexcept(std::is_nothrow_constructible_v<U, Args...>)
    {
        ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
    }
};

// A plane (a G-buffer's or an image's) or a buffer that its producer writes in full:
// page-aligned, and resizable without writing. `PlaneVector<float> v(n)` and `v.resize(n)`
// leave the new elements indeterminate, to be written before they are read; `assign` and
// `resize(n, value)` write as usual.
template <typename T>
using PlaneVector = std::vector<T, UnwrittenAlignedAllocator<T>>;

} // namespace clshade
