#pragma once
// The attention module's builds per instruction set: on x86-64 with GCC the hot loops are
// compiled for the baseline, AVX2 and AVX-512 (the module compiles with -ffp-contract=off, so
// no build fuses a multiply-add and all give the same bits), and the widest the CPU runs is
// chosen at run time. Elsewhere the baseline alone. Private to the module.

#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
#define FOVEA_ISA_BUILDS 1
#define FOVEA_ISA_INLINE inline __attribute__((always_inline))
#define FOVEA_TARGET_AVX2 __attribute__((target("avx2")))
#define FOVEA_TARGET_AVX512 \
  __attribute__((target("avx2,avx512f,avx512vl,avx512bw,avx512dq,prefer-vector-width=512")))
#else
#define FOVEA_ISA_BUILDS 0
#define FOVEA_ISA_INLINE inline
#define FOVEA_TARGET_AVX2
#define FOVEA_TARGET_AVX512
#endif

namespace fovea::attention::detail {

inline bool cpu_runs_avx512() noexcept {
#if FOVEA_ISA_BUILDS
  return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vl") &&
         __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512dq");
#else
  return false;
#endif
}

inline bool cpu_runs_avx2() noexcept {
#if FOVEA_ISA_BUILDS
  return __builtin_cpu_supports("avx2");
#else
  return false;
#endif
}

}  // namespace fovea::attention::detail
