/*
 * compat.h — portability layer for code that runs per sample (src/kernel/).
 *
 * Kernel code is plain C11 that also compiles as C++ (and so keeps a CUDA port one
 * step away): no VLAs, no recursion, no malloc, no stdio, no function pointers.
 * SKIN_DEVICE marks a function that may run per sample; SKIN_ASSERT checks our own
 * invariants (never user input, which host code validates before the kernel runs).
 */
#ifndef SKIN_COMPAT_H
#define SKIN_COMPAT_H

#include <assert.h>
#include <math.h>
#include <stdint.h>

#ifdef __cplusplus
#define SKIN_EXTERN_C_BEGIN extern "C" {
#define SKIN_EXTERN_C_END }
#else
#define SKIN_EXTERN_C_BEGIN
#define SKIN_EXTERN_C_END
#endif

/* A function the kernel calls per sample: inlined where the compiler agrees. */
#define SKIN_DEVICE static inline

#ifdef NDEBUG
#define SKIN_ASSERT(cond) ((void)0)
#else
#define SKIN_ASSERT(cond) assert(cond)
#endif

#define SKIN_PI 3.14159265358979323846f
#define SKIN_INV_PI 0.31830988618379067154f
#define SKIN_INV_2PI 0.15915494309189533577f
#define SKIN_INV_4PI 0.07957747154594766788f

/* Channel count of the RGB renderer: R = 700, G = 546.1, B = 435.8 nm (SPEC §3). */
#define SKIN_CHANNELS 3

#endif
