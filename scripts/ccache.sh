# Sourced by the build scripts: `launcher` holds the CMake flag that compiles through ccache when
# it is installed. Paths are hashed relative to the checkout, so clones in other folders on the
# same machine share the cache.
launcher=()
if command -v ccache >/dev/null; then
  launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
  export CCACHE_BASEDIR="$(pwd)" CCACHE_NOHASHDIR=1
fi
