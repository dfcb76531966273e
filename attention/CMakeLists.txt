fovea_add_module(NAME attention PUBLIC_DEPS fovea::core PRIVATE_DEPS opencv_imgproc)
if(TARGET fovea_attention AND CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  # The per-pixel kernels take square roots of variances, which are never negative. Without
  # errno for sqrt the compiler can keep them branch-free and vectorise the row loops
  # (results are unchanged: IEEE arithmetic, no fast-math). No product is fused into a sum
  # (-ffp-contract=off): the AVX-512 build of the row kernels has FMA instructions available
  # (AVX-512F includes them), and a fused a * b + c rounds once where the other builds and the
  # parity tests' reference round twice.
  target_compile_options(fovea_attention PRIVATE -fno-math-errno -ffp-contract=off)
endif()
