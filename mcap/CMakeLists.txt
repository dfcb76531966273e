# MCAP recordings (ros2 profile): a chunked, indexed writer that is a ros::ChannelSink, and a
# reader that checks CRCs, decompresses chunks and uses the summary when present.
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)
find_package(ZLIB REQUIRED)
fovea_add_module(NAME mcap
  PUBLIC_DEPS fovea::ros
  PRIVATE_DEPS PkgConfig::ZSTD PkgConfig::LZ4 ZLIB::ZLIB Threads::Threads)
