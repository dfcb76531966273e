// libFuzzer target: the range-sequence reader (io/include/fovea/io/range_sequence.hpp):
// sequence.json, range/intensity/mask PNGs, lines/ and poses.txt.
//
// The reader reads a folder, so the input is split into files written to a scratch folder
// (under $FOVEA_FUZZ_SCRATCH, else /dev/shm when it exists, else the temp folder; one per
// process, emptied each run). The parts are separated by the 4 bytes "\n##\n", in this order:
//   0 sequence.json   1 poses.txt   2 lines/000000.txt   3 range/000000.png
//   4 mask/000000.png   5 intensity/000000.png   6 range/000001.png
// An empty part writes no file (so missing files are explored too).
// Properties (a violation aborts): opening and reading every frame either succeeds or throws
// fovea::FormatError naming a file of the folder; nothing else escapes (no std::out_of_range
// from a parser, no cv::Exception, no nlohmann exception), nothing reads out of bounds, and a
// frame read is as large as sequence.json says.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <vector>

#include "fovea/core/errors.hpp"
#include "fovea/io/range_sequence.hpp"

namespace {

namespace fs = std::filesystem;

[[noreturn]] void fail(const char* what, const char* detail = "") {
  std::fprintf(stderr, "fuzz_sequence: property violated: %s %s\n", what, detail);
  std::abort();
}

const fs::path& scratch() {
  static const fs::path dir = [] {
    // libFuzzer ends with _Exit, so static destructors may not run: scripts/fuzz.sh points
    // FOVEA_FUZZ_SCRATCH at a folder it removes itself.
    if (const char* env = std::getenv("FOVEA_FUZZ_SCRATCH"); env && *env) {
      return fs::path(env) / ("fovea-fuzz-sequence-" + std::to_string(::getpid()));
    }
    const fs::path base =
        fs::is_directory("/dev/shm") ? fs::path("/dev/shm") : fs::temp_directory_path();
    return base / ("fovea-fuzz-sequence-" + std::to_string(::getpid()));
  }();
  return dir;
}

struct Cleanup {
  ~Cleanup() {
    std::error_code ec;
    fs::remove_all(scratch(), ec);
  }
} cleanup;

void write(const fs::path& path, std::string_view bytes) {
  fs::create_directories(path.parent_path());
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const char* const kNames[] = {"sequence.json",    "poses.txt",
                                       "lines/000000.txt", "range/000000.png",
                                       "mask/000000.png",  "intensity/000000.png",
                                       "range/000001.png"};
  const fs::path& dir = scratch();
  std::error_code ec;
  fs::remove_all(dir, ec);
  fs::create_directories(dir);

  const std::string_view input(reinterpret_cast<const char*>(data), size);
  constexpr std::string_view kSeparator = "\n##\n";
  std::size_t begin = 0;
  for (const char* name : kNames) {
    if (begin > input.size()) break;
    std::size_t end = input.find(kSeparator, begin);
    if (end == std::string_view::npos) end = input.size();
    if (end > begin) write(dir / name, input.substr(begin, end - begin));
    begin = end + kSeparator.size();
  }

  try {
    const fovea::io::RangeSequenceReader reader(dir);
    const auto& meta = reader.meta();
    for (std::uint32_t i = 0; i < meta.frames && i < 4; ++i) {
      const fovea::io::SequenceFrame frame = reader.read(i);
      if (frame.range_m.rows != meta.height || frame.range_m.cols != meta.width) {
        fail("a frame of the wrong size was returned");
      }
      if (!frame.row_elevation_rad.empty() &&
          frame.row_elevation_rad.size() != static_cast<std::size_t>(meta.height)) {
        fail("lines/ gave a row count other than the height");
      }
      if (!frame.truth.empty() && frame.truth.size() != frame.range_m.size()) {
        fail("a mask of the wrong size was returned");
      }
    }
  } catch (const fovea::FormatError& e) {
    if (e.path().rfind(dir.string(), 0) != 0)
      fail("FormatError names no file of the folder", e.what());
  } catch (const std::exception& e) {
    fail("an exception other than FormatError escaped:", e.what());
  }
  return 0;
}
