// trj make-mesh from the command line: every kind writes a closed triangle mesh that
// the library's OBJ reader accepts, with the face count asked for (bodies snap to
// 508 n^2 faces, pawns have 20 * 4^level); seeds and betas choose the body's shape;
// bad arguments give the documented exit code and one line on stderr; the output
// is replaced atomically (make-mesh has no --force: it overwrites).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "support/meshes.hpp"
#include "support/run.hpp"
#include "trj/io/obj.hpp"

using namespace trj;
using namespace trj::test;
namespace fs = std::filesystem;

namespace {

// Runs make-mesh and reads its output back; fails the test if either fails.
Mesh makeMesh(const std::string& args, const fs::path& out) {
  RunResult r = runTrj("-q make-mesh " + args + " --out " + out.string(), 120);
  EXPECT_EQ(r.exitCode, 0) << r.err;
  EXPECT_TRUE(fs::exists(out)) << out;
  return fs::exists(out) ? readObj(out.string()) : Mesh();
}

// A closed surface: every vertex used, Euler characteristic 2 (genus 0) when each
// undirected edge has two faces.
void expectClosedGenusZero(const Mesh& m, const std::string& what) {
  SCOPED_TRACE(what);
  ASSERT_GT(m.numFaces(), 0);
  EXPECT_TRUE(m.V.allFinite());
  EXPECT_EQ(m.F.minCoeff(), 0);
  EXPECT_EQ(m.F.maxCoeff(), m.numVertices() - 1);
  EXPECT_EQ(m.numVertices(), m.numFaces() / 2 + 2);  // V - E + F = 2 with E = 3F / 2
}

std::string readText(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

}  // namespace

TEST(CliMakeMesh, BodiesHaveTheSnappedFaceCountAndAreClosed) {
  auto dir = tempDir("cli-make-mesh-body");
  for (int faces : {500, 2000}) {
    const Mesh m = makeMesh("body --faces " + std::to_string(faces), dir / ("body" + std::to_string(faces) + ".obj"));
    // Snapped to the nearest 508 n^2: 508 and 2032 faces.
    EXPECT_EQ(m.numFaces(), faces == 500 ? 508 : 2032);
    EXPECT_LT(std::abs(m.numFaces() - faces), faces / 10 + 16) << "asked for " << faces;
    expectClosedGenusZero(m, "body " + std::to_string(faces));
    // Metres, Y up, feet near y = 0 (exactly at the mean shape; a drawn shape moves
    // them by millimetres): a person-sized body.
    const double height = m.V.col(1).maxCoeff() - m.V.col(1).minCoeff();
    EXPECT_GT(height, 1.2);
    EXPECT_LT(height, 2.2);
    EXPECT_NEAR(m.V.col(1).minCoeff(), 0.0, 0.02);
  }
  EXPECT_EQ(readText(dir / "body500.obj").rfind("# trj make-mesh body", 0), 0u) << "the header names the command";
}

TEST(CliMakeMesh, SeedsAndBetasChooseTheShape) {
  auto dir = tempDir("cli-make-mesh-shape");
  const Mesh a = makeMesh("body --faces 500 --seed 7", dir / "a.obj");
  const Mesh b = makeMesh("body --faces 500 --seed 7", dir / "b.obj");
  const Mesh c = makeMesh("body --faces 500 --seed 8", dir / "c.obj");
  const Mesh mean = makeMesh("body --faces 500 --betas 0", dir / "mean.obj");
  const Mesh tall = makeMesh("body --faces 500 --betas 2 0 0", dir / "tall.obj");
  EXPECT_EQ(readText(dir / "a.obj"), readText(dir / "b.obj")) << "the same seed gives the same file";
  ASSERT_EQ(a.F, c.F);
  EXPECT_GT((a.V - c.V).cwiseAbs().maxCoeff(), 1e-3) << "another seed gives another shape";
  ASSERT_EQ(mean.F, tall.F);
  EXPECT_GT((mean.V - tall.V).cwiseAbs().maxCoeff(), 1e-3) << "a non-zero beta changes the shape";
}

TEST(CliMakeMesh, PawnsHaveTwentyTimesFourToTheLevelFaces) {
  auto dir = tempDir("cli-make-mesh-pawn");
  for (int level : {1, 2, 3}) {
    const Mesh m = makeMesh("pawn --level " + std::to_string(level), dir / ("pawn" + std::to_string(level) + ".obj"));
    EXPECT_EQ(m.numFaces(), 20 << (2 * level));
    expectClosedGenusZero(m, "pawn level " + std::to_string(level));
    EXPECT_NEAR(m.V.col(1).minCoeff(), 0.0, 1e-9);
    EXPECT_NEAR(m.V.col(1).maxCoeff(), 1.2, 1e-9);
  }
}

TEST(CliMakeMesh, BadArgumentsGiveTheDocumentedExitCodeAndOneLine) {
  auto dir = tempDir("cli-make-mesh-bad");
  std::ofstream(dir / "file") << "x";
  struct Case {
    std::string args;
    int code;
    std::string needle;
  };
  const Case cases[] = {
      {"cube --out " + (dir / "c.obj").string(), 1, "cube"},
      {"body", 1, "--out"},
      {"body --faces many --out " + (dir / "c.obj").string(), 1, "--faces"},
      {"body --no-such-flag --out " + (dir / "c.obj").string(), 1, "--no-such-flag"},
      {"body --faces 0 --out " + (dir / "c.obj").string(), 2, "face count must be positive"},
      {"body --betas 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 --out " + (dir / "c.obj").string(), 2, "--betas"},
      {"pawn --level 7 --out " + (dir / "c.obj").string(), 2, "level must be in 1..6"},
      {"pawn --level 0 --out " + (dir / "c.obj").string(), 2, "level must be in 1..6"},
      // The output's folder is a file: a write failure.
      {"pawn --level 1 --out " + (dir / "file" / "c.obj").string(), 3, (dir / "file" / "c.obj").string()},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.args);
    RunResult r = runTrj("-q make-mesh " + c.args, 120);
    EXPECT_EQ(r.exitCode, c.code) << r.err;
    EXPECT_EQ(r.errLines(), 1) << r.err;
    EXPECT_NE(r.err.find(c.needle), std::string::npos) << r.err;
  }
  EXPECT_FALSE(fs::exists(dir / "c.obj"));
  for (const auto& e : fs::directory_iterator(dir)) EXPECT_EQ(e.path().filename(), "file");
}

TEST(CliMakeMesh, AnExistingOutputIsReplacedOnlyWithOverwriteAndAtomically) {
  auto dir = tempDir("cli-make-mesh-again");
  const fs::path out = dir / "mesh.obj";
  std::ofstream(out) << "previous content\n";
  RunResult refused = runTrj("-q make-mesh pawn --level 1 --out " + out.string(), 60);
  EXPECT_EQ(refused.exitCode, 1) << refused.err;
  EXPECT_EQ(refused.errLines(), 1) << refused.err;
  EXPECT_NE(refused.err.find(out.string() + ": exists (pass --overwrite"), std::string::npos) << refused.err;
  std::ifstream kept(out);
  std::string line;
  std::getline(kept, line);
  EXPECT_EQ(line, "previous content");
  const Mesh pawn = makeMesh("pawn --level 1 --overwrite", out);
  EXPECT_EQ(pawn.numFaces(), 80);
  const Mesh body = makeMesh("body --faces 500 --overwrite", out);
  EXPECT_EQ(body.numFaces(), 508);
  for (const auto& e : fs::directory_iterator(dir)) EXPECT_EQ(e.path().filename(), "mesh.obj") << "no temporary is left";
}

TEST(CliMakeMesh, HelpDocumentsKindsOptionsAndExitCodes) {
  RunResult r = runTrj("make-mesh --help", 60);
  EXPECT_EQ(r.exitCode, 0) << r.err;
  for (const char* needle : {"make-mesh", "body", "pawn", "--out", "--faces", "--seed", "--betas", "--level", "Exit codes",
                             "2  bad input"})
    EXPECT_NE(r.out.find(needle), std::string::npos) << needle << " missing from:\n" << r.out;
  r = runTrj("--help", 60);
  EXPECT_NE(r.out.find("make-mesh"), std::string::npos) << r.out;
}
