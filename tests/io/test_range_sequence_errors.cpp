// Malformed range sequences: every violation of the format is a FormatError naming the file
// and what is wrong. Each test starts from a valid sequence written by code and breaks one
// thing.

#include <gtest/gtest.h>

#include <functional>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "fovea/core/units.hpp"
#include "fovea/io/range_sequence.hpp"
#include "sequence_fixtures.hpp"

namespace fovea::io {
namespace {

using test::expect_format_error;
using test::TempDir;
namespace fs = std::filesystem;
using nlohmann::json;

constexpr std::uint32_t kFrames = 3;

// A valid 3-frame spherical sequence (8 x 6) with 8-bit intensity, masks in every frame, lines
// in frame 1 and poses.
fs::path write_valid(const TempDir& dir) {
  const fs::path folder = dir / "seq";
  RangeSequenceWriter writer(folder, test::small_spherical_meta(), WriterOptions{false, 8});
  for (std::uint32_t k = 0; k < kFrames; ++k) {
    SequenceFrame f;
    f.range_m = cv::Mat1f(6, 8, 3.0f + k);
    f.intensity = cv::Mat1f(6, 8, 0.5f);
    f.truth = cv::Mat1b(6, 8, kTruthBackground);
    f.truth(1, 1) = kTruthMoving;
    if (k == 1) {
      for (double deg : {12.5, 7.5, 2.5, -2.5, -7.5, -12.5}) {
        f.row_elevation_rad.push_back(deg_to_rad(deg));
      }
    }
    f.pose = StampedPose{k / 10.0, Pose::Identity()};
    writer.write(f);
  }
  writer.finish();
  return folder;
}

void open(const fs::path& folder) { RangeSequenceReader{folder}; }
void open_all(const fs::path& folder) { RangeSequenceReader{folder}.validate_all(); }

void write_png(const fs::path& path, const cv::Mat& image) {
  ASSERT_TRUE(cv::imwrite(path.string(), image)) << path;
}

TEST(RangeSequenceErrors, TheValidFixtureReads) {
  TempDir dir;
  const fs::path folder = write_valid(dir);
  EXPECT_NO_THROW(open_all(folder));
  const SequenceSummary s = summarize(RangeSequenceReader(folder));
  EXPECT_EQ(s.frames_with_truth, 3u);
  EXPECT_EQ(s.frames_with_lines, 1u);
  EXPECT_TRUE(s.has_intensity);
  EXPECT_TRUE(s.has_poses);
}

TEST(RangeSequenceErrors, MissingFolderOrSequenceJson) {
  TempDir dir;
  expect_format_error([&] { open(dir / "nowhere"); }, dir / "nowhere", "no such");
  const fs::path folder = write_valid(dir);
  fs::remove(folder / "sequence.json");
  expect_format_error([&] { open(folder); }, folder / "sequence.json", "missing");
  expect_format_error([&] { (void)read_meta(folder); }, folder / "sequence.json", "missing");
  test::write_text(dir / "plain-file", "x");
  expect_format_error([&] { open(dir / "plain-file"); }, dir / "plain-file", "is not a folder");
}

// sequence.json variants: each edit of the valid file and the phrase its error must hold.
struct JsonCase {
  const char* what;
  std::function<void(json&)> edit;
  const char* phrase;
};

TEST(RangeSequenceErrors, SequenceJsonViolations) {
  TempDir dir;
  const fs::path folder = write_valid(dir);
  const fs::path json_path = folder / "sequence.json";
  const json valid = json::parse(test::read_text(json_path));
  const std::vector<JsonCase> cases = {
      {"format missing", [](json& j) { j.erase("format"); }, "missing required key \"format\""},
      {"frames missing", [](json& j) { j.erase("frames"); }, "missing required key \"frames\""},
      {"width missing", [](json& j) { j.erase("width"); }, "missing required key \"width\""},
      {"height missing", [](json& j) { j.erase("height"); }, "missing required key \"height\""},
      {"rate missing", [](json& j) { j.erase("frame_rate_hz"); },
       "missing required key \"frame_rate_hz\""},
      {"unit missing", [](json& j) { j.erase("range_unit_m"); },
       "missing required key \"range_unit_m\""},
      {"projection missing", [](json& j) { j.erase("projection"); },
       "missing required key \"projection\""},
      {"type missing", [](json& j) { j["projection"].erase("type"); },
       "missing required key \"projection.type\""},
      {"fov_h missing", [](json& j) { j["projection"].erase("fov_h_deg"); },
       "missing required key \"projection.fov_h_deg\""},
      {"fov_v missing", [](json& j) { j["projection"].erase("fov_v_deg"); },
       "missing required key \"projection.fov_v_deg\""},
      {"fx missing",
       [](json& j) {
         j["projection"] = {{"type", "pinhole"}, {"fy", 5}, {"cx", 3}, {"cy", 2}};
       },
       "missing required key \"projection.fx\""},
      {"cy missing",
       [](json& j) {
         j["projection"] = {{"type", "pinhole"}, {"fx", 5}, {"fy", 5}, {"cx", 3}};
       },
       "missing required key \"projection.cy\""},
      {"width as string", [](json& j) { j["width"] = "8"; },
       "key \"width\" must be an integer, got string"},
      {"frames fractional", [](json& j) { j["frames"] = 2.5; },
       "key \"frames\" must be an integer, got number"},
      {"rate as string", [](json& j) { j["frame_rate_hz"] = "25"; },
       "key \"frame_rate_hz\" must be a number, got string"},
      {"unit as bool", [](json& j) { j["range_unit_m"] = true; },
       "key \"range_unit_m\" must be a number, got boolean"},
      {"format as number", [](json& j) { j["format"] = 1; },
       "key \"format\" must be a string, got number"},
      {"name as number", [](json& j) { j["name"] = 5; }, "key \"name\" must be a string"},
      {"description as object", [](json& j) { j["description"] = json::object(); },
       "key \"description\" must be a string, got object"},
      {"max range as string", [](json& j) { j["max_range_m"] = "20"; },
       "key \"max_range_m\" must be a number"},
      {"motion as bool", [](json& j) { j["camera_motion"] = false; },
       "key \"camera_motion\" must be a string"},
      {"projection as string", [](json& j) { j["projection"] = "spherical"; },
       "key \"projection\" must be an object, got string"},
      {"fov as string", [](json& j) { j["projection"]["fov_h_deg"] = "90"; },
       "key \"projection.fov_h_deg\" must be a number"},
      {"centre as null", [](json& j) { j["projection"]["az_center_deg"] = nullptr; },
       "key \"projection.az_center_deg\" must be a number, got null"},
      {"format version", [](json& j) { j["format"] = "range-sequence/2"; },
       "unknown format version \"range-sequence/2\""},
      {"other format", [](json& j) { j["format"] = "tum-rgbd"; }, "unknown format version"},
      {"projection type", [](json& j) { j["projection"]["type"] = "fisheye"; },
       "unknown projection type \"fisheye\""},
      {"zero frames", [](json& j) { j["frames"] = 0; }, "frames = 0 must be positive"},
      {"negative frames", [](json& j) { j["frames"] = -3; }, "frames = -3 must be positive"},
      {"too many frames", [](json& j) { j["frames"] = 1000001; }, "too large"},
      {"zero width", [](json& j) { j["width"] = 0; }, "width = 0 must be positive"},
      {"negative height", [](json& j) { j["height"] = -6; }, "height = -6 must be positive"},
      {"zero rate", [](json& j) { j["frame_rate_hz"] = 0; }, "frame_rate_hz = 0 must be positive"},
      {"negative unit", [](json& j) { j["range_unit_m"] = -0.001; },
       "range_unit_m = -0.001 must be positive"},
      {"zero max range", [](json& j) { j["max_range_m"] = 0.0; },
       "max_range_m = 0 must be positive"},
      {"zero fov", [](json& j) { j["projection"]["fov_h_deg"] = 0; },
       "fov_h_deg = 0 must be in (0, 360]"},
      {"negative fov_v", [](json& j) { j["projection"]["fov_v_deg"] = -10; },
       "fov_v_deg = -10 must be in (0, 180]"},
      {"field beyond the pole", [](json& j) { j["projection"]["el_center_deg"] = 80; },
       "beyond +-90 deg"},
      {"zero fx",
       [](json& j) {
         j["projection"] = {{"type", "pinhole"}, {"fx", 0}, {"fy", 5}, {"cx", 3}, {"cy", 2}};
       },
       "projection.fx = 0 must be positive"},
      {"negative fy",
       [](json& j) {
         j["projection"] = {{"type", "pinhole"}, {"fx", 5}, {"fy", -5}, {"cx", 3}, {"cy", 2}};
       },
       "projection.fy = -5 must be positive"},
      {"camera motion", [](json& j) { j["camera_motion"] = "panning"; },
       "camera_motion = \"panning\" must be \"static\" or \"moving\""},
  };
  for (const JsonCase& c : cases) {
    SCOPED_TRACE(c.what);
    json edited = valid;
    c.edit(edited);
    test::write_text(json_path, edited.dump(2));
    expect_format_error([&] { open(folder); }, json_path, c.phrase);
    expect_format_error([&] { (void)read_meta(folder); }, json_path, c.phrase);
  }
  test::write_text(json_path, valid.dump(2));
  EXPECT_NO_THROW(open(folder));
}

TEST(RangeSequenceErrors, BrokenJson) {
  TempDir dir;
  const fs::path folder = write_valid(dir);
  const fs::path json_path = folder / "sequence.json";
  test::write_text(json_path, "{ \"format\": \"range-sequence/1\", \"frames\": 3, ");
  expect_format_error([&] { open(folder); }, json_path, "broken JSON");
  // The parser's own message (with its position) is kept.
  try {
    open(folder);
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("parse error"), std::string::npos) << e.what();
  }
  test::write_text(json_path, "");
  expect_format_error([&] { open(folder); }, json_path, "broken JSON");
  test::write_text(json_path, "[1, 2, 3]");
  expect_format_error([&] { open(folder); }, json_path, "must hold a JSON object, got array");
}

TEST(RangeSequenceErrors, MissingRangeFolderOrFrames) {
  TempDir dir;
  const fs::path folder = write_valid(dir);
  fs::remove(folder / "range/000001.png");
  expect_format_error([&] { open(folder); }, folder / "range/000001.png", "missing frame file");
  fs::remove_all(folder / "range");
  expect_format_error([&] { open(folder); }, folder / "range", "missing folder");
  test::write_text(folder / "range", "not a folder");
  expect_format_error([&] { open(folder); }, folder / "range", "must be a folder");
}

TEST(RangeSequenceErrors, GapInRangeFrames) {
  TempDir dir;
  const fs::path folder = write_valid(dir);
  // Frames 0, 2, 3 instead of 0, 1, 2: frame 3 is beyond `frames`, frame 1 is missing.
  fs::rename(folder / "range/000001.png", folder / "range/000003.png");
  expect_format_error([&] { open(folder); }, folder / "range/000003.png", "extra frame file");
  fs::rename(folder / "range/000003.png", folder / "range/000004.png");
  expect_format_error([&] { open(folder); }, folder / "range/000004.png",
                      "sequence.json says 3 frames");
}

TEST(RangeSequenceErrors, ExtraFrameFilesInEveryFolder) {
  TempDir dir;
  const fs::path folder = write_valid(dir);
  for (const std::string sub : {"range", "intensity", "mask"}) {
    SCOPED_TRACE(sub);
    fs::copy_file(folder / sub / "000000.png", folder / sub / "000003.png");
    expect_format_error([&] { open(folder); }, folder / sub / "000003.png", "extra frame file");
    fs::remove(folder / sub / "000003.png");
  }
  fs::copy_file(folder / "lines/000001.txt", folder / "lines/000007.txt");
  expect_format_error([&] { open(folder); }, folder / "lines/000007.txt", "extra frame file");
  fs::remove(folder / "lines/000007.txt");
  EXPECT_NO_THROW(open(folder));
}

TEST(RangeSequenceErrors, StrayNamesInFrameFolders) {
  TempDir dir;
  const fs::path folder = write_valid(dir);
  const struct {
    const char* file;
  } cases[] = {{"range/1.png"},     {"range/0000001.png"}, {"range/000001.PNG"},
               {"mask/000001.jpg"}, {"lines/000001.png"},  {"intensity/frame.png"}};
  for (const auto& c : cases) {
    SCOPED_TRACE(c.file);
    test::write_text(folder / c.file, "x");
    expect_format_error([&] { open(folder); }, folder / c.file, "not a frame file name");
    fs::remove(folder / c.file);
  }
  fs::create_directories(folder / "mask/old");
  expect_format_error([&] { open(folder); }, folder / "mask/old", "unexpected folder");
  fs::remove(folder / "mask/old");
  test::write_text(folder / "range/.DS_Store", "hidden files are ignored");
  EXPECT_NO_THROW(open(folder));
}

TEST(RangeSequenceErrors, IntensityIsAllOrNothing) {
  TempDir dir;
  const fs::path folder = write_valid(dir);
  fs::remove(folder / "intensity/000002.png");
  expect_format_error([&] { open(folder); }, folder / "intensity/000002.png", "missing frame file");
  // Masks and lines are per frame: a frame without them is fine.
  fs::remove(folder / "intensity/000000.png");
  fs::remove(folder / "intensity/000001.png");
  fs::remove(folder / "mask/000000.png");
  fs::remove(folder / "lines/000001.txt");
  const RangeSequenceReader reader(folder);
  EXPECT_FALSE(reader.has_intensity());
  EXPECT_FALSE(reader.has_truth(0));
  EXPECT_TRUE(reader.has_truth(1));
  EXPECT_NO_THROW(reader.validate_all());
}

TEST(RangeSequenceErrors, WrongImageSize) {
  TempDir dir;
  const fs::path folder = write_valid(dir);
  const struct {
    const char* file;
    cv::Mat image;
  } cases[] = {{"range/000001.png", cv::Mat(6, 7, CV_16UC1, cv::Scalar(100))},
               {"range/000002.png", cv::Mat(5, 8, CV_16UC1, cv::Scalar(100))},
               {"intensity/000001.png", cv::Mat(6, 9, CV_8UC1, cv::Scalar(100))},
               {"mask/000000.png", cv::Mat(8, 6, CV_8UC1, cv::Scalar(0))}};
  for (const auto& c : cases) {
    SCOPED_TRACE(c.file);
    const std::string original = test::read_text(folder / c.file);
    write_png(folder / c.file, c.image);
    EXPECT_NO_THROW(open(folder));  // the constructor does not decode images
    expect_format_error([&] { open_all(folder); }, folder / c.file, "wrong image size");
    test::write_text(folder / c.file, original);
  }
  EXPECT_NO_THROW(open_all(folder));
}

TEST(RangeSequenceErrors, WrongBitDepthOrColour) {
  TempDir dir;
  const fs::path folder = write_valid(dir);
  const struct {
    const char* file;
    cv::Mat image;
    const char* phrase;
  } cases[] = {
      {"range/000000.png", cv::Mat(6, 8, CV_8UC1, cv::Scalar(3)),
       "must be a 16-bit grey PNG, got an 8-bit image"},
      {"range/000001.png", cv::Mat(6, 8, CV_16UC3, cv::Scalar(3, 3, 3)),
       "colour image with 3 channels"},
      {"mask/000002.png", cv::Mat(6, 8, CV_16UC1, cv::Scalar(255)),
       "must be an 8-bit grey PNG, got a 16-bit image"},
      {"mask/000000.png", cv::Mat(6, 8, CV_8UC3, cv::Scalar(0, 0, 255)), "colour image"},
      {"intensity/000000.png", cv::Mat(6, 8, CV_8UC4, cv::Scalar(1, 2, 3, 4)),
       "colour image with 4 channels"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.file);
    const std::string original = test::read_text(folder / c.file);
    write_png(folder / c.file, c.image);
    expect_format_error([&] { open_all(folder); }, folder / c.file, c.phrase);
    test::write_text(folder / c.file, original);
  }
  // 16-bit intensity is allowed as well as 8-bit.
  write_png(folder / "intensity/000001.png", cv::Mat(6, 8, CV_16UC1, cv::Scalar(65535)));
  const RangeSequenceReader reader(folder);
  EXPECT_FLOAT_EQ(reader.read(1).intensity(2, 2), 1.0f);
  EXPECT_FLOAT_EQ(reader.read(0).intensity(2, 2), 128.0f / 255.0f);  // 0.5 in 8 bits
}

TEST(RangeSequenceErrors, UnreadablePng) {
  TempDir dir;
  const fs::path folder = write_valid(dir);
  const fs::path range = folder / "range/000002.png";
  const std::string bytes = test::read_text(range);
  test::write_text(range, bytes.substr(0, bytes.size() / 2));
  expect_format_error([&] { open_all(folder); }, range, "truncated");
  test::write_text(range, bytes.substr(0, bytes.size() - 4));  // IEND cut short
  expect_format_error([&] { open_all(folder); }, range, "truncated");
  test::write_text(range, "P5 8 6 65535 not a png at all");
  expect_format_error([&] { open_all(folder); }, range, "is not a PNG file");
  test::write_text(range, "");
  expect_format_error([&] { open_all(folder); }, range, "is not a PNG file");
  test::write_text(range, bytes);
  const fs::path mask = folder / "mask/000001.png";
  const std::string mask_bytes = test::read_text(mask);
  test::write_text(mask, mask_bytes.substr(0, 40));
  expect_format_error([&] { RangeSequenceReader(folder).read(1); }, mask, "truncated");
}

TEST(RangeSequenceErrors, MaskValuesFollowCdnet) {
  TempDir dir;
  const fs::path folder = write_valid(dir);
  cv::Mat1b mask(6, 8, kTruthBackground);
  mask(0, 0) = 255;
  mask(0, 1) = 170;
  mask(0, 2) = 50;  // CDnet shadow: treated as unknown
  mask(0, 3) = 85;  // CDnet outside the region of interest: unknown
  mask(0, 4) = 254;
  mask(0, 5) = 1;
  write_png(folder / "mask/000000.png", mask);
  const cv::Mat1b truth = RangeSequenceReader(folder).read(0).truth;
  EXPECT_EQ(truth(0, 0), 255);
  EXPECT_EQ(truth(0, 1), 170);
  EXPECT_EQ(truth(0, 2), 170);
  EXPECT_EQ(truth(0, 3), 170);
  EXPECT_EQ(truth(0, 4), 170);
  EXPECT_EQ(truth(0, 5), 170);
  EXPECT_EQ(truth(0, 6), 0);
}

TEST(RangeSequenceErrors, BadLinesFiles) {
  TempDir dir;
  const fs::path folder = write_valid(dir);
  const fs::path lines = folder / "lines/000001.txt";
  const struct {
    const char* text;
    const char* phrase;
  } cases[] = {
      {"12\n7\n2\n-2\n-7\n", "has 5 rows, must have one per image row (height = 6)"},
      {"12\n7\n2\n-2\n-7\n-12\n-13\n", "has 7 rows"},
      {"12\n7\nnan\n-2\n-7\n-12\n", "row 3: elevation is not finite"},
      {"12\n7\ninf\n-2\n-7\n-12\n", "row 3: elevation is not finite"},
      {"16\n7\n2\n-2\n-7\n-12\n", "row 1: elevation 16 deg is outside the field [-15, 15]"},
      {"12\n7\n2\n-2\n-7\n-15.5\n", "row 6: elevation -15.5 deg is outside the field"},
      {"12\n7\n8\n-2\n-7\n-12\n", "row 3: elevation 8 deg is above the previous row's 7"},
      {"12\n7\n2 deg\n-2\n-7\n-12\n", "line 3: \"2 deg\" is not a number"},
      {"12\n7\n2\n-2\n-7\n-12\nfoo\n", "line 7: \"foo\" is not a number"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.text);
    test::write_text(lines, c.text);
    expect_format_error([&] { RangeSequenceReader(folder).read(1); }, lines, c.phrase);
    expect_format_error([&] { open_all(folder); }, lines, c.phrase);
  }
  // Equal rows (a doubled line), the field's edges and a trailing blank line are fine.
  test::write_text(lines, "15\n7\n7\n-2\n-7\n-15\n\n");
  const auto rows = RangeSequenceReader(folder).read(1).row_elevation_rad;
  ASSERT_EQ(rows.size(), 6u);
  EXPECT_DOUBLE_EQ(rows[0], deg_to_rad(15.0));
  EXPECT_DOUBLE_EQ(rows[2], deg_to_rad(7.0));
}

TEST(RangeSequenceErrors, LinesOnlyForSpherical) {
  TempDir dir;
  const fs::path folder = write_valid(dir);
  json j = json::parse(test::read_text(folder / "sequence.json"));
  j["projection"] = {{"type", "pinhole"}, {"fx", 50}, {"fy", 50}, {"cx", 3.5}, {"cy", 2.5}};
  test::write_text(folder / "sequence.json", j.dump());
  expect_format_error([&] { open(folder); }, folder / "lines/000001.txt",
                      "only allowed with the spherical projection");
  fs::remove_all(folder / "lines");
  EXPECT_NO_THROW(open_all(folder));
}

TEST(RangeSequenceErrors, BadPoses) {
  TempDir dir;
  const fs::path folder = write_valid(dir);
  const fs::path poses = folder / "poses.txt";
  const struct {
    const char* text;
    const char* phrase;
  } cases[] = {
      {"0 0 0 0 0 0 0 1\n0.1 0 0 0 0 0 0 1\n", "has 2 pose lines, sequence.json says 3 frames"},
      {"0 0 0 0 0 0 0 1\n0.1 0 0 0 0 0 0 1\n0.2 0 0 0 0 0 0 1\n0.3 0 0 0 0 0 0 1\n",
       "has 4 pose lines"},
      {"", "has 0 pose lines"},
      {"0 0 0 0 0 0 0 1\n0.1 0 0 0 0 0 1\n0.2 0 0 0 0 0 0 1\n", "line 2: has 7 values, expected 8"},
      {"0 0 0 0 0 0 0 1 5\n0.1 0 0 0 0 0 0 1\n0.2 0 0 0 0 0 0 1\n", "line 1: has 9 values"},
      {"# header\n0 0 0 0 0 0 0 1\n0.1 0 0 x 0 0 0 1\n0.2 0 0 0 0 0 0 1\n",
       "line 3: \"x\" is not a number"},
      {"0 0 0 0 0 0 0 1\n0.1,0,0,0,0,0,0,1\n0.2 0 0 0 0 0 0 1\n", "line 2: \"0.1,0,0,0,0,0,0,1\""},
      {"0 0 0 0 0 0 0 1\n0.1 0 0 0 0 0 0 1.01\n0.2 0 0 0 0 0 0 1\n",
       "line 2: quaternion (qx qy qz qw) has norm 1.01"},
      {"0 0 0 0 0 0 0 0\n0.1 0 0 0 0 0 0 1\n0.2 0 0 0 0 0 0 1\n", "unit quaternion"},
      {"0 0 0 0 0 0 0 1\n0.1 0 nan 0 0 0 0 1\n0.2 0 0 0 0 0 0 1\n", "line 2: holds a NaN"},
      {"0 0 0 0 0 0 0 1\n0.1 0 0 0 0 0 0 1\nnan 0 0 0 0 0 0 1\n", "line 3: holds a NaN"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.text);
    test::write_text(poses, c.text);
    expect_format_error([&] { open(folder); }, poses, c.phrase);
  }
  // Within 1e-3 of unit length is accepted (and normalised).
  test::write_text(poses, "0 0 0 0 0 0 0 1.0009\n0.1 0 0 0 0 0 0 1\n0.2 0 0 0 0 0 0 1\n");
  EXPECT_NO_THROW(open(folder));
}

}  // namespace
}  // namespace fovea::io
