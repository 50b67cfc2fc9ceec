// OBJ reading and writing, and every malformed-input class named in the issue.
#include <gtest/gtest.h>

#include <fstream>

#include "support/meshes.hpp"
#include "support/files.hpp"
#include "trj/core/error.hpp"
#include "trj/io/obj.hpp"

using namespace trj;
using namespace trj::test;

namespace {
std::string errorOf(const std::string& path) {
  try {
    readObj(path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(Obj, RoundTrip) {
  auto dir = tempDir("obj-roundtrip");
  Mesh m = jitter(icosphere(2), 0.01, 2);
  writeObj((dir / "m.obj").string(), m, "made by a test\nsecond line");
  Mesh r = readObj((dir / "m.obj").string());
  ASSERT_EQ(r.numVertices(), m.numVertices());
  ASSERT_EQ(r.F, m.F);
  EXPECT_LT((r.V - m.V).cwiseAbs().maxCoeff(), 1e-8);
}

TEST(Obj, PolygonsAreTriangulatedAndExtrasIgnored) {
  auto dir = tempDir("obj-quads");
  auto p = test::writeTextFile(dir / "q.obj",
                               "# a quad and a pentagon\nmtllib missing.mtl\no thing\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
                               "v 2 0 0\nvt 0 0\nvn 0 0 1\nusemtl red\nf 1/1/1 2/1/1 3/1/1 4/1/1\nf 2 5 3\ns off\n");
  Mesh m = readObj(p);
  EXPECT_EQ(m.numVertices(), 5);
  EXPECT_EQ(m.numFaces(), 3);
  // Lines trj does not read are not parsed at all, however malformed: a skin weight
  // of inf (undefined behaviour in tinyobjloader), lines and points, groups.
  p = test::writeTextFile(dir / "extras.obj",
                          "g one\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvw 1 inf 0.5\nl 1 \x12\np 3\ng two\nvt 1 1e-2147483649 0\n"
                          "vn 0 0 1\nf 1/1/1 2/-1/1 3//1\n");
  m = readObj(p);
  EXPECT_EQ(m.numVertices(), 3);
  EXPECT_EQ(m.numFaces(), 1);
}

TEST(Obj, NegativeIndicesAreRelative) {
  auto dir = tempDir("obj-neg");
  Mesh m = readObj(test::writeTextFile(dir / "n.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\n"));
  EXPECT_EQ(m.F(0, 0), 0);
  EXPECT_EQ(m.F(0, 2), 2);
}

TEST(Obj, MalformedInputsNameTheFileAndProblem) {
  auto dir = tempDir("obj-bad");
  std::string e;
  e = errorOf(test::writeTextFile(dir / "empty.obj", ""));
  EXPECT_NE(e.find("empty.obj: file is empty"), std::string::npos) << e;
  e = errorOf(test::writeTextFile(dir / "range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n"));
  EXPECT_NE(e.find("range.obj"), std::string::npos) << e;
  EXPECT_NE(e.find("range.obj:4: face uses vertex 9"), std::string::npos) << e;
  e = errorOf(test::writeTextFile(dir / "nan.obj", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n"));
  EXPECT_NE(e.find("nan.obj:2: non-finite"), std::string::npos) << e;
  // Finite for strtod, NaN (0 times 10 to a huge power) or undefined behaviour (an
  // exponent past 2^31) for tinyobjloader's parser: found by fuzzing
  // (tests/data/fuzz/obj/exponent-*.obj).
  e = errorOf(test::writeTextFile(dir / "exponent.obj", "v 0 0 0\nv 0.0E79898085 0 0\nv 0 1 0\nf 1 2 3\n"));
  EXPECT_NE(e.find("exponent.obj:2: '0.0E79898085' has an exponent out of range"), std::string::npos) << e;
  e = errorOf(test::writeTextFile(dir / "exponent2.obj", "v 0 0 0\nv 1e-2147483649 0 0\nv 0 1 0\nf 1 2 3\n"));
  EXPECT_NE(e.find("exponent2.obj:2: '1e-2147483649' has an exponent out of range"), std::string::npos) << e;
  // Up to 4 digits of exponent (leading zeros aside) are numbers as strtod reads them.
  EXPECT_NO_THROW(readObj(test::writeTextFile(dir / "exponent3.obj", "v 0 0 0\nv 1e-0300 0 0\nv 0 1e00001 0\nf 1 2 3\n")));
  e = errorOf(test::writeTextFile(dir / "word.obj", "v 0 0 0\nv 1 0 0\nv 0 one 0\nf 1 2 3\n"));
  EXPECT_NE(e.find("word.obj:3: 'one' is not a number"), std::string::npos) << e;
  e = errorOf(test::writeTextFile(dir / "short.obj", "v 0 0\nf 1 1 1\n"));
  EXPECT_NE(e.find("short.obj:1: vertex has fewer than 3"), std::string::npos) << e;
  e = errorOf((dir / "missing.obj").string());
  EXPECT_NE(e.find("missing.obj: no such file"), std::string::npos) << e;
  e = errorOf(dir.string());
  EXPECT_NE(e.find("is a folder"), std::string::npos) << e;
  std::string binary(2048, '\0');
  for (size_t i = 0; i < binary.size(); ++i) binary[i] = char((i * 131) % 256);
  e = errorOf(test::writeTextFile(dir / "binary.obj", binary));
  EXPECT_NE(e.find("binary.obj: binary data"), std::string::npos) << e;
  e = errorOf(test::writeTextFile(dir / "nofaces.obj", "v 0 0 0\nv 1 0 0\n"));
  EXPECT_NE(e.find("no faces"), std::string::npos) << e;
  e = errorOf(test::writeTextFile(dir / "text.obj", "hello world\nthis is not a mesh\n"));
  EXPECT_NE(e.find("no vertices"), std::string::npos) << e;
}
