/* The benchmark's yardstick: reads the same G-buffer planes as shade_pixels (position,
 * normal, material) for the same chunks and writes the same RGBA8 output, doing no
 * lighting. Its time is the memory-bound floor the shading kernel is measured against. */
__kernel void copy_gbuffer(__global const float* px, __global const float* py,
                           __global const float* pz, __global const float* nx,
                           __global const float* ny, __global const float* nz,
                           __global const uint* material, __global const uint* chunks,
                           uint chunk_count, __global uint* out_rgba8)
{
    uint chunk = get_global_id(0);
    if (chunk >= chunk_count)
        return;
    uint base = chunks[chunk];
    float16 sum = vload16(0, px + base) + vload16(0, py + base) + vload16(0, pz + base) +
                  vload16(0, nx + base) + vload16(0, ny + base) + vload16(0, nz + base);
    uint16 bits = as_uint16(sum) ^ vload16(0, material + base);
    vstore16(bits, 0, out_rgba8 + base);
}
