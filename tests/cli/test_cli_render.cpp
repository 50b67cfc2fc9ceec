// trj render from the command line: a still OBJ, a PC2 animation with a contact
// sheet and a GIF, and bad inputs (one stderr line, exit code 2, nothing written).
#include <gtest/gtest.h>

#include <fstream>

#include "support/meshes.hpp"
#include "support/run.hpp"
#include "trj/io/image.hpp"
#include "trj/io/obj.hpp"
#include "trj/io/pc2.hpp"

using namespace trj;
using namespace trj::test;
namespace fs = std::filesystem;

namespace {
// A sphere standing on the floor that bounces over `frames` frames.
PointCache bouncing(const Mesh& m, int frames) {
  PointCache c;
  for (int t = 0; t < frames; ++t) {
    Vertices V = m.V;
    V.col(1).array() += 1.0 + 0.5 * std::sin(0.4 * t);
    c.frames.push_back(V);
  }
  return c;
}
int countFiles(const fs::path& dir) {
  int n = 0;
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(dir, ec); !ec && it != fs::recursive_directory_iterator(); ++it)
    n += it->is_regular_file();
  return n;
}
}  // namespace

TEST(CliRender, StillObjWritesOneFrame) {
  auto dir = tempDir("cli-render-still");
  writeObj((dir / "s.obj").string(), icosphere(2));
  RunResult r = runTrj("-q --threads 1 render " + (dir / "s.obj").string() + " --size 64x48 --out-dir " +
                       (dir / "still").string());
  ASSERT_EQ(r.exitCode, 0) << r.err;
  Image frame = readImage((dir / "still" / "frames" / "frame_00000.png").string());
  EXPECT_EQ(frame.width, 64);
  EXPECT_EQ(frame.height, 48);
  // Something was drawn: not every pixel has the background colour of the corner.
  int differing = 0;
  for (size_t i = 0; i + 2 < frame.rgb.size(); i += 3)
    differing += frame.rgb[i] != frame.rgb[0] || frame.rgb[i + 1] != frame.rgb[1] || frame.rgb[i + 2] != frame.rgb[2];
  EXPECT_GT(differing, 64 * 48 / 20);
  EXPECT_EQ(countFiles(dir / "still"), 1);  // a still has one frame and nothing else was asked for
}

TEST(CliRender, Pc2AnimationWithContactSheetAndGif) {
  auto dir = tempDir("cli-render-pc2");
  Mesh m = icosphere(2);
  writeObj((dir / "s.obj").string(), m);
  writePc2((dir / "a.pc2").string(), bouncing(m, 12));
  RunResult r = runTrj("-q --threads 1 render " + (dir / "s.obj").string() + " --pc2 " + (dir / "a.pc2").string() +
                       " --size 48x48 --contact-sheet 4 --gif --no-png --out-dir " + (dir / "anim").string());
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_NE(r.out.find("contact_sheet.png"), std::string::npos) << r.out;
  Image sheet = readImage((dir / "anim" / "contact_sheet.png").string());
  EXPECT_GE(sheet.width * sheet.height, 4 * 48 * 48);  // four 48 x 48 panels (plus labels)
  std::ifstream gif((dir / "anim" / "preview.gif").string(), std::ios::binary);
  char magic[6] = {};
  gif.read(magic, 6);
  EXPECT_EQ(std::string(magic, 6), "GIF89a");
  EXPECT_FALSE(fs::exists(dir / "anim" / "frames"));  // --no-png
  EXPECT_EQ(countFiles(dir / "anim"), 2);
  // A second render into the folder is refused (exit 1, naming it and what is
  // there) and leaves the first one as it was.
  const auto sheetBefore = fs::last_write_time(dir / "anim" / "contact_sheet.png");
  r = runTrj("-q --threads 1 render " + (dir / "s.obj").string() + " --pc2 " + (dir / "a.pc2").string() +
             " --size 40x40 --contact-sheet 4 --gif --no-png --out-dir " + (dir / "anim").string());
  EXPECT_EQ(r.exitCode, 1) << r.err;
  EXPECT_EQ(r.errLines(), 1) << r.err;
  EXPECT_NE(r.err.find((dir / "anim").string() + ": holds an earlier preview (contact_sheet.png, preview.gif); pass --overwrite"),
            std::string::npos) << r.err;
  EXPECT_EQ(fs::last_write_time(dir / "anim" / "contact_sheet.png"), sheetBefore);

  // Every 3rd frame as PNG: frames 0, 3, 6, 9.
  r = runTrj("-q --threads 1 render " + (dir / "s.obj").string() + " --pc2 " + (dir / "a.pc2").string() +
             " --size 32x32 --frames 3 --out-dir " + (dir / "every").string());
  ASSERT_EQ(r.exitCode, 0) << r.err;
  for (int t : {0, 3, 6, 9}) {
    char name[32];
    std::snprintf(name, sizeof name, "frame_%05d.png", t);
    EXPECT_TRUE(fs::exists(dir / "every" / "frames" / name)) << name;
  }
  EXPECT_EQ(countFiles(dir / "every"), 4);
  // --overwrite replaces the frames whole: every 6th frame leaves no frame 3 or 9 behind.
  r = runTrj("-q --threads 1 render " + (dir / "s.obj").string() + " --pc2 " + (dir / "a.pc2").string() +
             " --size 32x32 --frames 6 --overwrite --out-dir " + (dir / "every").string());
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_EQ(countFiles(dir / "every"), 2);
  EXPECT_TRUE(fs::exists(dir / "every" / "frames" / "frame_00006.png"));
}

TEST(CliRender, BadInputsGiveOneLineAndExitCode2) {
  auto dir = tempDir("cli-render-bad");
  Mesh m = icosphere(2);
  writeObj((dir / "s.obj").string(), m);
  writePc2((dir / "wrong.pc2").string(), bouncing(icosphere(1), 5));  // 42 points for a 162-vertex mesh
  std::ofstream(dir / "garbage.pc2", std::ios::binary) << "POINTCACHE2";  // shorter than its header
  struct Case {
    std::string args, needle;
  };
  std::vector<Case> cases = {
      {(dir / "missing.obj").string(), "missing.obj"},
      {(dir / "s.obj").string() + " --pc2 " + (dir / "wrong.pc2").string(), "wrong.pc2"},
      {(dir / "s.obj").string() + " --pc2 " + (dir / "missing.pc2").string(), "missing.pc2"},
      {(dir / "s.obj").string() + " --pc2 " + (dir / "garbage.pc2").string(), "garbage.pc2"},
      {(dir / "s.obj").string() + " --size 4x4", "--size"},
  };
  for (const auto& c : cases) {
    fs::path out = dir / "out";
    RunResult r = runTrj("-q --threads 1 render " + c.args + " --gif --out-dir " + out.string(), 60);
    EXPECT_EQ(r.exitCode, 2) << c.args << ": " << r.err;
    EXPECT_EQ(r.errLines(), 1) << c.args << ": " << r.err;
    EXPECT_NE(r.err.find(c.needle), std::string::npos) << r.err;
    EXPECT_EQ(countFiles(out), 0) << c.args;
  }
  // The vertex-count mismatch names both counts.
  RunResult r = runTrj("-q render " + (dir / "s.obj").string() + " --pc2 " + (dir / "wrong.pc2").string() +
                       " --out-dir " + (dir / "out").string());
  EXPECT_NE(r.err.find("42"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("162"), std::string::npos) << r.err;
}

TEST(CliRender, DatasetSequencesSideBySide) {
  auto dir = tempDir("cli-render-dataset");
  const std::string ds = (dir / "ds").string();
  std::ofstream((dir / "ds.json").string())
      << R"({"source": "builtin", "out": ")" << ds
      << R"(", "builtin": {"faces": 500, "train_subjects": 1, "test_subjects": 0, "frames": 8,
             "categories": ["coverage", "hop"], "coverage_sequences": 1, "coverage_frames": 8}})";
  ASSERT_EQ(runTrj("-q --threads 1 make-dataset --config " + (dir / "ds.json").string()).exitCode, 0);
  RunResult r = runTrj("-q --threads 1 render --dataset " + ds + " --sequence train00_coverage --sequence train00_hop" +
                       " --size 48x64 --contact-sheet 2 --no-png --out-dir " + (dir / "sheet").string());
  ASSERT_EQ(r.exitCode, 0) << r.err;
  Image sheet = readImage((dir / "sheet" / "contact_sheet.png").string());
  EXPECT_GE(sheet.width, 2 * 48) << "two panels side by side";
  // A misspelt sequence names the dataset and suggests the right one; nothing is written.
  r = runTrj("-q --threads 1 render --dataset " + ds + " --sequence train00_hopp --out-dir " + (dir / "bad").string());
  EXPECT_EQ(r.exitCode, 2);
  EXPECT_EQ(r.errLines(), 1) << r.err;
  EXPECT_NE(r.err.find("did you mean 'train00_hop'"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "bad" / "contact_sheet.png"));
  r = runTrj("-q render --sequence train00_hop --out-dir " + (dir / "bad").string());
  EXPECT_EQ(r.exitCode, 2);
  EXPECT_NE(r.err.find("needs --dataset"), std::string::npos) << r.err;
}
