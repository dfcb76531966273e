# OpenCV's background subtractors behind fovea's Attention interface.
# bgsegm (MOG, CNT, GSOC) comes from libopencv-contrib-dev; without it only MOG2 and KNN exist.
# workload.hpp: the benchmark workload (recorded scenes, replay, upscaled frames).
fovea_add_module(NAME peers PUBLIC_DEPS fovea::attention fovea::loop PRIVATE_DEPS opencv_video opencv_imgproc)
if(TARGET fovea_peers)
  find_package(OpenCV 4 QUIET COMPONENTS bgsegm)
  find_path(FOVEA_BGSEGM_INCLUDE_DIR opencv2/bgsegm.hpp PATHS ${OpenCV_INCLUDE_DIRS} NO_DEFAULT_PATH)
  if(TARGET opencv_bgsegm AND FOVEA_BGSEGM_INCLUDE_DIR)
    target_link_libraries(fovea_peers PRIVATE opencv_bgsegm)
    target_compile_definitions(fovea_peers PRIVATE FOVEA_PEERS_HAVE_BGSEGM=1)
  else()
    message(STATUS "fovea: peers built without bgsegm (MOG, CNT, GSOC): libopencv-contrib-dev missing")
  endif()
endif()
