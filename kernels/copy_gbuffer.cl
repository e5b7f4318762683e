/* The benchmark's yardstick: reads the same G-buffer planes as shade_pixels (position,
 * normal, material) for the same chunks and writes the same output (packed RGBA8, or four
 * float planes with CLS_OUTPUT_FLOAT), doing no lighting. Its time is the memory-bound
 * floor the shading kernel is measured against. CLS_CHUNK: pixels per work-item, as in
 * shade_pixels.cl. */
#include "diagnostics.h"
#include "layout.h"
#ifndef CLS_CHUNK
#define CLS_CHUNK CLS_CHUNK_PIXELS
#endif

#include "chunk_prefetch.h"

__kernel void copy_gbuffer(__global const float* px, __global const float* py, __global const float* pz,
                           __global const float* nx, __global const float* ny, __global const float* nz,
                           __global const uint* material, __global const uint* chunks, uint chunk_count,
#ifdef CLS_OUTPUT_FLOAT
                           __global float* out_r, __global float* out_g, __global float* out_b, __global float* out_a
#else
                           __global uint* out_rgba8
#endif
)
{
    uint chunk = get_global_id(0);
    if (chunk >= chunk_count)
        return;
    cls_prefetch_chunk(px, py, pz, nx, ny, nz, material, chunks, chunk, chunk_count);
    for (uint part = 0; part < CLS_CHUNK; part += 16) {
        uint base = chunks[chunk] + part;
        float16 p = vload16(0, px + base) + vload16(0, py + base) + vload16(0, pz + base);
        float16 n = vload16(0, nx + base) + vload16(0, ny + base) + vload16(0, nz + base);
        uint16 m = vload16(0, material + base);
#ifdef CLS_OUTPUT_FLOAT
        vstore16(p, 0, out_r + base);
        vstore16(n, 0, out_g + base);
        vstore16(p * n, 0, out_b + base);
        vstore16(as_float16(m), 0, out_a + base);
#else
        vstore16(as_uint16(p + n) ^ m, 0, out_rgba8 + base);
#endif
    }
}
