/* The constants and records the host and the kernels share besides the lighting model's
 * (kernels/shading_model.h), written once in the common subset of OpenCL C and C++; the
 * host static_asserts the record sizes and takes its constants from here.
 */
#ifndef CLSHADE_LAYOUT_H
#define CLSHADE_LAYOUT_H

/* Pixels a work-item shades by default (kernels may be built with another CLS_CHUNK, a
 * multiple of it); every G-buffer plane's rows are padded to a multiple of it. */
#define CLS_CHUNK_PIXELS 16

/* Side of the square screen tiles that get light lists. */
#define CLS_TILE 16

/* Sentinel in the G-buffer's material plane: nothing covers this pixel. */
#define CLS_NO_MATERIAL 0xFFFFFFFFu

/* One object as the vertex kernel sees it. Matrices are row-major: to_space rows are
 * (m00 m01 m02 t0) ..., so a position maps to (row0 . (p, 1), row1 . (p, 1), row2 . (p, 1));
 * normal_matrix rows are (n00 n01 n02 0) ... */
typedef struct ClsVertexObject {
    float to_space[12];
    float normal_matrix[12];
    unsigned int first_vertex; /* into the concatenated vertex planes */
    unsigned int vertex_count;
    unsigned int material;
    unsigned int pad;
} ClsVertexObject;

#endif
