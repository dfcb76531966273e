fovea_add_module(NAME attention PUBLIC_DEPS fovea::core PRIVATE_DEPS opencv_imgproc)
if(TARGET fovea_attention AND CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  # The per-pixel kernels take square roots of variances, which are never negative. Without
  # errno for sqrt the compiler can keep them branch-free and vectorise the row loops
  # (results are unchanged: IEEE arithmetic, no fast-math).
  target_compile_options(fovea_attention PRIVATE -fno-math-errno)
endif()
