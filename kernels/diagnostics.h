/* Included first by every kernel file. PoCL's Clang warns (-Wpsabi) wherever a 16-float
 * vector is passed to a function on an x86 CPU without AVX-512, before those calls are
 * inlined; a kernel compiled whole has no such ABI boundary. Silenced, so that building a
 * kernel prints nothing. */
#ifdef __clang__
#pragma clang diagnostic ignored "-Wpsabi"
#endif
