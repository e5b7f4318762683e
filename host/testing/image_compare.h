// Comparing two RGBA8 renderings of one scene, as the agreement checks against an
// independent OpenGL implementation do: on the pixels both cover, how many channels lie
// within a tolerance; and on how many pixels the coverage itself differs.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

namespace clshade {

struct ImageAgreement {
    int width = 0, height = 0;
    size_t covered_a = 0, covered_b = 0; // pixels that differ from the background
    size_t covered_both = 0;
    size_t coverage_mismatch = 0; // covered in exactly one image
    size_t within_tolerance = 0;  // of covered_both: every channel within `tolerance`
    int max_difference = 0;       // largest channel difference on covered_both (0..255)
    double mean_difference = 0;   // mean over channels of covered_both

    double fraction_within() const { return covered_both ? double(within_tolerance) / covered_both : 1.0; }
    // Mismatched pixels as a fraction of the pixels either image covers.
    double fraction_coverage_mismatch() const
    {
        size_t either = covered_both + coverage_mismatch;
        return either ? double(coverage_mismatch) / either : 0.0;
    }
    std::string summary() const;
};

// Compares two 8-bit RGBA images of the same size. A pixel is covered where it differs
// from `background` (RGBA8, R in the lowest byte) in any channel. Throws InputError when a
// file cannot be read or the sizes differ.
ImageAgreement compare_rgba8_files(const std::filesystem::path& a, const std::filesystem::path& b,
                                   uint32_t background, int tolerance);

} // namespace clshade
