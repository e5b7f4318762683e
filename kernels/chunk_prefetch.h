/* The G-buffer prefetch the shading kernel and its copy-kernel yardstick share.
 *
 * Where covered chunks come in short runs (a small object on the screen), the hardware
 * prefetcher restarts at every run and the loads wait on memory: fetch the planes of the
 * chunk CLS_PREFETCH places ahead in the list when it does not follow on from this one
 * (with every pixel covered the list is one run: no prefetch). Clang on x86-64 only;
 * CLS_NO_PREFETCH turns it off. */
#ifndef CLS_CHUNK_PREFETCH_H
#define CLS_CHUNK_PREFETCH_H

#define CLS_PREFETCH 8

__attribute__((always_inline)) inline void cls_prefetch_chunk(
    __global const float* px, __global const float* py, __global const float* pz, __global const float* nx,
    __global const float* ny, __global const float* nz, __global const uint* material, __global const uint* chunks,
    uint chunk, uint chunk_count)
{
#if defined(__clang__) && defined(__x86_64__) && !defined(CLS_NO_PREFETCH)
    if (chunk + CLS_PREFETCH < chunk_count) {
        uint ahead = chunks[chunk + CLS_PREFETCH];
        if (ahead != chunks[chunk] + CLS_PREFETCH * CLS_CHUNK) {
            for (uint part = 0; part < CLS_CHUNK; part += 16) {
                __builtin_prefetch(px + ahead + part);
                __builtin_prefetch(py + ahead + part);
                __builtin_prefetch(pz + ahead + part);
                __builtin_prefetch(nx + ahead + part);
                __builtin_prefetch(ny + ahead + part);
                __builtin_prefetch(nz + ahead + part);
                __builtin_prefetch(material + ahead + part);
            }
        }
    }
#endif
}

#endif
