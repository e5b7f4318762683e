/* Included first by every kernel file. PoCL's Clang warns (-Wpsabi) wherever a 16-float
 * vector is passed to a function on an x86 CPU without AVX-512, before those calls are
 * inlined; a kernel compiled whole has no such ABI boundary. Silenced, so that building a
 * kernel prints nothing.
 * CLS_STRICT_WARNINGS (the tests, with -Werror: host/opencl/device_options.h): Clang's
 * warning groups beyond its defaults, as errors. PoCL refuses -W options other than
 * -Werror and -w, so they are turned on here. Not -Wundef (PoCL's own opencl-c-base.h
 * trips it) nor -Wunused-macros (the shared headers define macros for other kernels). */
#ifdef __clang__
#pragma clang diagnostic ignored "-Wpsabi"
#ifdef CLS_STRICT_WARNINGS
#pragma clang diagnostic error "-Wall"
#pragma clang diagnostic error "-Wextra"
/* A variant leaves unused, by design, the parameters that serve only other variants'
 * code (the light-list arguments without CLS_LIGHT_LISTS, ...). */
#pragma clang diagnostic ignored "-Wunused-parameter"
#pragma clang diagnostic error "-Wshadow"
#pragma clang diagnostic error "-Wdouble-promotion"
#pragma clang diagnostic error "-Wfloat-conversion"
#pragma clang diagnostic error "-Wimplicit-int-conversion"
#pragma clang diagnostic error "-Wsign-conversion"
#endif
#endif
