// .npy / .npz reading and writing (trj/io/npy.hpp). All files are generated here:
// by the writer under test, or byte by byte in the layouts numpy and CPython's
// zipfile produce (hand-built headers, a hand-built zip container with its own CRC).
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>

#include "support/errors.hpp"
#include "trj/core/error.hpp"
#include "trj/io/npy.hpp"

namespace fs = std::filesystem;
using trj::DType;
using trj::InputError;
using trj::NpyArray;
using trj::NpzArchive;
using trj::test::inputErrorOf;

namespace {

// ---- independent helpers (deliberately not the code under test) ---------------

uint32_t bitwiseCrc32(const std::string& s) {
  uint32_t c = 0xFFFFFFFFu;
  for (unsigned char b : s) {
    c ^= b;
    for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
  }
  return ~c;
}

void le(std::string& s, uint64_t v, int bytes) {
  for (int i = 0; i < bytes; ++i) s.push_back(char((v >> (8 * i)) & 0xFF));
}
uint64_t rdle(const std::string& s, size_t at, int bytes) {
  uint64_t v = 0;
  for (int i = 0; i < bytes; ++i) v |= uint64_t(static_cast<unsigned char>(s[at + size_t(i)])) << (8 * i);
  return v;
}

template <class T>
std::string bytesOf(const std::vector<T>& v) {
  std::string s(v.size() * sizeof(T), '\0');
  if (!v.empty()) std::memcpy(s.data(), v.data(), s.size());
  return s;
}

/// A .npy blob with header dict text `dict` exactly as given, padded with spaces to
/// `align` and ended by '\n'.
std::string npyBlob(const std::string& dict, const std::string& data, int major = 1, size_t align = 64) {
  const size_t prefix = major == 1 ? 10 : 12;
  std::string h = dict;
  h.append((align - (prefix + h.size() + 1) % align) % align, ' ');
  h += '\n';
  std::string out("\x93NUMPY", 6);
  out.push_back(char(major));
  out.push_back('\0');
  le(out, h.size(), major == 1 ? 2 : 4);
  return out + h + data;
}

enum class ZipStyle {
  plain,           // classic records, sizes in the local header
  cpythonZip64,    // zipfile's force_zip64: real sizes plus a ZIP64 extra in local headers only
  dataDescriptor,  // streaming writers: zero sizes in the local header, a descriptor after the data
  fullZip64,       // ZIP64 everywhere (trj's own writer before libzip): 0xFFFFFFFF sizes and offsets
                   // with ZIP64 extra fields in both headers, ZIP64 end records
};

/// Appends little-endian fields, each {value, bytes}.
void put(std::string& s, std::initializer_list<std::pair<uint64_t, int>> fields) {
  for (const auto& [v, bytes] : fields) le(s, v, bytes);
}

/// A zip archive of stored members, built by hand (field by field as in APPNOTE.TXT).
std::string handZip(const std::vector<std::pair<std::string, std::string>>& members, ZipStyle style,
                    const std::string& comment = "") {
  std::string out, cd;
  const uint64_t n = members.size();
  for (const auto& [name, data] : members) {
    const uint64_t offset = out.size(), size = data.size();
    const uint32_t crc = bitwiseCrc32(data);
    const bool dd = style == ZipStyle::dataDescriptor, full = style == ZipStyle::fullZip64;
    const uint64_t size32 = full ? 0xFFFFFFFFu : size;
    std::string extra, cdExtra;
    if (style == ZipStyle::cpythonZip64 || full) put(extra, {{1, 2}, {16, 2}, {size, 8}, {size, 8}});
    if (full) put(cdExtra, {{1, 2}, {24, 2}, {size, 8}, {size, 8}, {offset, 8}});
    // Local header: signature, version needed, flags, method (stored), time, date
    // (1980-01-01), CRC, sizes, name and extra lengths.
    put(out, {{0x04034b50, 4}, {full ? 45 : 20, 2}, {dd ? 8 : 0, 2}, {0, 2}, {0, 2}, {0x21, 2},
              {dd ? 0 : crc, 4}, {dd ? 0 : size32, 4}, {dd ? 0 : size32, 4}, {name.size(), 2}, {extra.size(), 2}});
    out += name + extra + data;
    if (dd) put(out, {{0x08074b50, 4}, {crc, 4}, {size, 4}, {size, 4}});
    // Central directory header: as the local one after "version made by", then the
    // comment length, disk, internal and external attributes and the header's offset.
    put(cd, {{0x02014b50, 4}, {full ? 0x032D : 0x0314, 2}, {full ? 45 : 20, 2}, {dd ? 8 : 0, 2}, {0, 2}, {0, 2},
             {0x21, 2}, {crc, 4}, {size32, 4}, {size32, 4}, {name.size(), 2}, {cdExtra.size(), 2}, {0, 2},
             {0, 2}, {0, 2}, {0, 4}, {full ? 0xFFFFFFFFu : offset, 4}});
    cd += name + cdExtra;
  }
  const uint64_t cdOffset = out.size();
  out += cd;
  if (style == ZipStyle::fullZip64) {
    const uint64_t end64 = out.size();
    put(out, {{0x06064b50, 4}, {44, 8}, {0x032D, 2}, {45, 2}, {0, 4}, {0, 4}, {n, 8}, {n, 8},
              {cd.size(), 8}, {cdOffset, 8}});                      // ZIP64 end record
    put(out, {{0x07064b50, 4}, {0, 4}, {end64, 8}, {1, 4}});      // its locator
  }
  put(out, {{0x06054b50, 4}, {0, 2}, {0, 2}, {n, 2}, {n, 2}, {cd.size(), 4}, {cdOffset, 4},
            {comment.size(), 2}});
  return out + comment;
}

void expectSame(const NpyArray& a, const NpyArray& b, const std::string& what = "") {
  EXPECT_EQ(int(a.dtype), int(b.dtype)) << what;
  EXPECT_EQ(a.shape, b.shape) << what;
  EXPECT_EQ(a.itemsize, b.itemsize) << what;
  EXPECT_TRUE(a.data == b.data) << what << ": data differs";
}

const std::vector<DType> kNumeric = {DType::f4, DType::f8, DType::i1, DType::i4, DType::i8,
                                     DType::u1, DType::u4, DType::u8, DType::b1};

/// Distinct values every numeric dtype holds exactly.
std::vector<double> valuesFor(DType t, size_t n) {
  std::vector<double> v(n);
  for (size_t i = 0; i < n; ++i) {
    const double k = double(i);
    switch (t) {
      case DType::f4: v[i] = k * 0.25 - 3.5; break;
      case DType::f8: v[i] = k * 0.1 - 2.0; break;
      case DType::i1: v[i] = double(int(i % 256) - 128); break;
      case DType::u1: v[i] = double(i % 256); break;
      case DType::i4: v[i] = k * 1000003.0 - 5e6; break;
      case DType::u4: v[i] = k * 4000037.0; break;
      case DType::i8: v[i] = k * 1e12 - 7e12; break;
      case DType::u8: v[i] = k * 1e15; break;
      case DType::b1: v[i] = i % 3 == 0 ? 1.0 : 0.0; break;
      default: break;
    }
  }
  return v;
}

class Npz : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("trj_test_npz_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  static std::string slurp(const std::string& p) {
    std::ifstream in(p, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
  }
  static void spit(const std::string& p, const std::string& bytes) {
    std::ofstream out(p, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), std::streamsize(bytes.size()));
  }
  /// A motion-like archive with every dtype and shape class the format supports.
  static NpzArchive sampleArchive() {
    NpzArchive a;
    const int64_t N = 7;
    a["poses"] = NpyArray::fromDoubles(valuesFor(DType::f8, N * 156), {N, 156});
    a["trans"] = NpyArray::fromDoubles(valuesFor(DType::f4, N * 3), {N, 3}, DType::f4);
    a["betas"] = NpyArray::fromDoubles(valuesFor(DType::f8, 16), {16});
    a["mocap_framerate"] = NpyArray::fromDoubles({120.0}, {});
    a["gender"] = NpyArray::fromString("female");
    a["gender_bytes"] = NpyArray::fromString("male", false);
    a["kintree_table"] = NpyArray::fromInt64({4294967295, 0, 0, 0, 1, 2, 0, 1, 2, 3, 4, 5}, {2, 6}, DType::u4);
    a["shapedirs"] = NpyArray::fromDoubles(valuesFor(DType::f8, 5 * 3 * 4), {5, 3, 4});
    a["empty"] = NpyArray::fromDoubles({}, {0, 3});
    for (DType t : kNumeric)
      a["dtype_" + trj::dtypeName(t, 0)] = NpyArray::fromDoubles(valuesFor(t, 24), {2, 3, 4}, t);
    return a;
  }
  fs::path dir_;
};

// ---- .npy ---------------------------------------------------------------------------

TEST_F(Npz, EveryDtypeAndShapeClassRoundTrips) {
  const std::vector<std::vector<int64_t>> shapes = {{}, {5}, {2, 3}, {2, 3, 4}, {0}, {3, 0, 2}};
  for (DType t : kNumeric) {
    for (const auto& shape : shapes) {
      int64_t n = 1;
      for (int64_t d : shape) n *= d;
      const std::vector<double> v = valuesFor(t, size_t(n));
      const NpyArray a = NpyArray::fromDoubles(v, shape, t);
      const std::string what = trj::describe(a);
      ASSERT_EQ(a.data.size(), size_t(n * a.itemsize)) << what;
      const NpyArray b = trj::parseNpy(trj::serializeNpy(a), "mem");
      expectSame(a, b, what);
      EXPECT_EQ(b.toDoubles(), v) << what;
    }
    const NpyArray a = NpyArray::fromDoubles(valuesFor(t, 6), {2, 3}, t);
    trj::writeNpy(path("a.npy"), a);
    expectSame(a, trj::readNpy(path("a.npy")), "file");
  }
}

TEST_F(Npz, ExtremeValuesSurviveBitExactly) {
  const double inf = std::numeric_limits<double>::infinity();
  const NpyArray f = NpyArray::fromDoubles(
      {std::nan(""), inf, -inf, -0.0, 4.9e-324, std::numeric_limits<double>::max()}, {6});
  expectSame(f, trj::parseNpy(trj::serializeNpy(f), "mem"));
  const NpyArray i = NpyArray::fromInt64({std::numeric_limits<int64_t>::min(), std::numeric_limits<int64_t>::max(), -1}, {3});
  EXPECT_EQ(trj::parseNpy(trj::serializeNpy(i), "mem").toInt64(), i.toInt64());
  const NpyArray u = NpyArray::fromInt64({4294967295, 0}, {2}, DType::u4);
  EXPECT_EQ(trj::parseNpy(trj::serializeNpy(u), "mem").toInt64(), (std::vector<int64_t>{4294967295, 0}));
  const NpyArray u8 = NpyArray::fromDoubles({18446744073709549568.0}, {1}, DType::u8);
  EXPECT_EQ(trj::parseNpy(trj::serializeNpy(u8), "mem").toDoubles()[0], 18446744073709549568.0);
}

TEST_F(Npz, HeaderBytesMatchNumpy) {
  // np.save of np.zeros((2, 3)): keys sorted, 20 growth spaces after the dict, padded so
  // that magic + version + length + header is 128 bytes, '\n' last.
  const NpyArray a = NpyArray::fromDoubles(std::vector<double>(6, 0.0), {2, 3});
  const std::string bytes = trj::serializeNpy(a);
  std::string expected("\x93NUMPY\x01\x00\x76\x00", 10);
  expected += "{'descr': '<f8', 'fortran_order': False, 'shape': (2, 3), }";
  expected.append(58, ' ');
  expected += "\n";
  ASSERT_EQ(expected.size(), 128u);
  ASSERT_EQ(bytes.size(), 128u + 48u);
  EXPECT_EQ(bytes.substr(0, 128), expected);
  EXPECT_EQ(bytes.substr(128), std::string(48, '\0'));

  // The dict numpy writes for each kind, and its framing rules.
  const std::vector<std::pair<NpyArray, std::string>> cases = {
      {NpyArray::fromDoubles({1.0}, {}), "{'descr': '<f8', 'fortran_order': False, 'shape': (), }"},
      {NpyArray::fromDoubles(std::vector<double>(16, 0.0), {16}), "{'descr': '<f8', 'fortran_order': False, 'shape': (16,), }"},
      {NpyArray::fromString("female"), "{'descr': '<U6', 'fortran_order': False, 'shape': (), }"},
      {NpyArray::fromString("female", false), "{'descr': '|S6', 'fortran_order': False, 'shape': (), }"},
      {NpyArray::fromDoubles({1, 0}, {2}, DType::b1), "{'descr': '|b1', 'fortran_order': False, 'shape': (2,), }"},
      {NpyArray::fromDoubles({1, 0}, {2}, DType::u1), "{'descr': '|u1', 'fortran_order': False, 'shape': (2,), }"},
      {NpyArray::fromDoubles({1, 0}, {1, 2}, DType::i4), "{'descr': '<i4', 'fortran_order': False, 'shape': (1, 2), }"},
      {NpyArray::fromDoubles(std::vector<double>(6890 * 3, 0.0), {6890, 3}, DType::f4),
       "{'descr': '<f4', 'fortran_order': False, 'shape': (6890, 3), }"},
  };
  for (const auto& [arr, dict] : cases) {
    const std::string s = trj::serializeNpy(arr);
    const size_t headerLen = size_t(rdle(s, 8, 2));
    EXPECT_EQ((10 + headerLen) % 64, 0u) << dict;
    EXPECT_EQ(s[10 + headerLen - 1], '\n') << dict;
    EXPECT_EQ(s.substr(10, dict.size()), dict);
    const size_t growth = arr.shape.empty() ? 0 : 21 - std::to_string(arr.shape[0]).size();
    EXPECT_GE(headerLen, dict.size() + growth + 1) << dict;
    EXPECT_EQ(s.find_first_not_of(' ', 10 + dict.size()), 10 + headerLen - 1) << dict;
    EXPECT_EQ(s.size(), 10 + headerLen + arr.data.size()) << dict;
  }
}

TEST_F(Npz, ReadsHeaderVariantsOtherWritersProduce) {
  const std::vector<double> v = {1, 2, 3, 4, 5, 6};
  const std::string data = bytesOf(v);
  const std::vector<std::string> dicts = {
      "{'descr': '<f8', 'fortran_order': False, 'shape': (2, 3), }",
      "{'shape': (2, 3), 'fortran_order': False, 'descr': '<f8'}",
      "{'fortran_order': False, 'descr': '<f8', 'shape': (2,3)}",
      "{\"descr\": \"<f8\", \"fortran_order\": False, \"shape\": (2, 3)}",
      "{'descr':'<f8','fortran_order':False,'shape':(2L, 3L),}",  // Python 2
      "  { 'descr' : u'<f8' , 'fortran_order' : False , 'shape' : ( 2 , 3 , ) }",
      "{'descr': '=f8', 'fortran_order': False, 'shape': (2, 3), }",
      "{'descr': 'f8', 'fortran_order': False, 'shape': (2, 3), }",
  };
  for (const std::string& d : dicts) {
    for (size_t align : {64, 16, 1}) {
      for (int major : {1, 2, 3}) {
        const NpyArray a = trj::parseNpy(npyBlob(d, data, major, align), "mem");
        EXPECT_EQ(int(a.dtype), int(DType::f8)) << d;
        EXPECT_EQ(a.shape, (std::vector<int64_t>{2, 3})) << d;
        EXPECT_EQ(a.toDoubles(), v) << d;
      }
    }
  }
  // Single-byte types with every byte-order mark, and shapes written as '()' and '(n,)'.
  for (const char* descr : {"|u1", "=u1", "<u1", ">u1", "u1"}) {
    const NpyArray a = trj::parseNpy(
        npyBlob(std::string("{'descr': '") + descr + "', 'fortran_order': False, 'shape': (3,), }", "\x01\x02\xff"), "mem");
    EXPECT_EQ(a.toInt64(), (std::vector<int64_t>{1, 2, 255})) << descr;
  }
  const NpyArray b = trj::parseNpy(npyBlob("{'descr': '|b1', 'fortran_order': False, 'shape': (), }", "\x01"), "mem");
  EXPECT_EQ(b.ndim(), 0);
  EXPECT_EQ(b.toDoubles(), std::vector<double>{1.0});
  const NpyArray s = trj::parseNpy(npyBlob("{'descr': '>S4', 'fortran_order': False, 'shape': (), }", "male"), "mem");
  EXPECT_EQ(s.toString(), "male");
}

TEST_F(Npz, FortranOrderIsTransposedToCOrder) {
  // Element (i, j, k) holds 100 i + 10 j + k; Fortran order stores i fastest.
  const int64_t I = 2, J = 3, K = 4;
  std::vector<int32_t> f;
  for (int64_t k = 0; k < K; ++k)
    for (int64_t j = 0; j < J; ++j)
      for (int64_t i = 0; i < I; ++i) f.push_back(int32_t(100 * i + 10 * j + k));
  const NpyArray a = trj::parseNpy(
      npyBlob("{'descr': '<i4', 'fortran_order': True, 'shape': (2, 3, 4), }", bytesOf(f)), "mem");
  ASSERT_EQ(a.shape, (std::vector<int64_t>{I, J, K}));
  const std::vector<int64_t> c = a.toInt64();
  for (int64_t i = 0; i < I; ++i)
    for (int64_t j = 0; j < J; ++j)
      for (int64_t k = 0; k < K; ++k) EXPECT_EQ(c[size_t((i * J + j) * K + k)], 100 * i + 10 * j + k);

  // 2-d, 8-byte elements: a 3 x 2 matrix written column by column.
  const NpyArray m = trj::parseNpy(
      npyBlob("{'descr': '<f8', 'fortran_order': True, 'shape': (3, 2), }", bytesOf(std::vector<double>{1, 3, 5, 2, 4, 6})),
      "mem");
  EXPECT_EQ(m.toDoubles(), (std::vector<double>{1, 2, 3, 4, 5, 6}));
  // Strings (wider elements) and 1-d / 0-d arrays, where the order changes nothing.
  std::string us;
  for (const char* w : {"ab", "cd", "ef", "gh"})  // (2, 2) '<U2' in Fortran order: ab(0,0) cd(1,0) ef(0,1) gh(1,1)
    for (const char* p = w; *p; ++p) le(us, uint32_t(*p), 4);
  const NpyArray u = trj::parseNpy(npyBlob("{'descr': '<U2', 'fortran_order': True, 'shape': (2, 2), }", us), "mem");
  std::string row0(reinterpret_cast<const char*>(u.data.data()), 16);
  EXPECT_EQ(row0, std::string("a\0\0\0b\0\0\0e\0\0\0f\0\0\0", 16));
  const NpyArray one = trj::parseNpy(
      npyBlob("{'descr': '<f8', 'fortran_order': True, 'shape': (3,), }", bytesOf(std::vector<double>{1, 2, 3})), "mem");
  EXPECT_EQ(one.toDoubles(), (std::vector<double>{1, 2, 3}));
  // Written back, the array is C order and reads the same.
  expectSame(a, trj::parseNpy(trj::serializeNpy(a), "mem"));
}

TEST_F(Npz, StringsOfBothKinds) {
  const NpyArray g = NpyArray::fromString("female");
  EXPECT_EQ(int(g.dtype), int(DType::unicode));
  EXPECT_EQ(g.itemsize, 24);
  EXPECT_EQ(g.ndim(), 0);
  EXPECT_EQ(trj::parseNpy(trj::serializeNpy(g), "mem").toString(), "female");
  const std::string utf8 = "Zo\xc3\xab \xe2\x82\xac \xf0\x9f\x98\x80";  // Zoë € 😀: 2-, 3- and 4-byte UTF-8
  const NpyArray w = NpyArray::fromString(utf8);
  EXPECT_EQ(w.itemsize, 4 * 7);
  EXPECT_EQ(trj::parseNpy(trj::serializeNpy(w), "mem").toString(), utf8);
  const NpyArray b = NpyArray::fromString("male", false);
  EXPECT_EQ(int(b.dtype), int(DType::bytes));
  EXPECT_EQ(b.itemsize, 4);
  EXPECT_EQ(trj::parseNpy(trj::serializeNpy(b), "mem").toString(), "male");
  // numpy gives '' a width of 1; trailing NULs of a wider field are padding.
  EXPECT_EQ(NpyArray::fromString("").itemsize, 4);
  EXPECT_EQ(NpyArray::fromString("").toString(), "");
  EXPECT_EQ(NpyArray::fromString("", false).itemsize, 1);
  const NpyArray padded = trj::parseNpy(npyBlob("{'descr': '|S6', 'fortran_order': False, 'shape': (), }",
                                                std::string("male\0\0", 6)), "mem");
  EXPECT_EQ(padded.toString(), "male");
  std::string u6;
  for (char c : std::string("male")) le(u6, uint32_t(c), 4);
  u6.append(8, '\0');
  const NpyArray upadded = trj::parseNpy(npyBlob("{'descr': '<U6', 'fortran_order': False, 'shape': (), }", u6), "mem");
  EXPECT_EQ(upadded.toString(), "male");
  // A 1-element 1-d string array is accepted; more elements or numbers are not.
  const NpyArray one = trj::parseNpy(npyBlob("{'descr': '|S4', 'fortran_order': False, 'shape': (1,), }", "male"), "mem");
  EXPECT_EQ(one.toString(), "male");
  const NpyArray two = trj::parseNpy(npyBlob("{'descr': '|S2', 'fortran_order': False, 'shape': (2,), }", "abcd"), "mem");
  EXPECT_NE(inputErrorOf([&] { two.toString("gender"); }).find("gender: expected a single string"), std::string::npos);
  EXPECT_NE(inputErrorOf([&] { NpyArray::fromDoubles({1}, {}).toString("gender"); }).find("got float64 ()"),
            std::string::npos);
  EXPECT_NE(inputErrorOf([&] { g.toDoubles("gender"); }).find("gender: expected a numeric array, got <U6 ()"),
            std::string::npos);
  // Invalid text is refused in both directions.
  inputErrorOf([] { NpyArray::fromString("bad \xff byte"); });
  inputErrorOf([] { NpyArray::fromString("cut \xe2\x82"); });
  std::string bad;
  le(bad, 0xD800, 4);  // a lone surrogate is not a code point
  inputErrorOf([&] { trj::parseNpy(npyBlob("{'descr': '<U1', 'fortran_order': False, 'shape': (), }", bad), "m").toString(); });
}

TEST_F(Npz, ConversionsCheckTheirInput) {
  EXPECT_EQ(NpyArray::fromDoubles({3, -4}, {2}).toInt64(), (std::vector<int64_t>{3, -4}));
  EXPECT_NE(inputErrorOf([] { NpyArray::fromDoubles({1.5}, {1}).toInt64("betas"); }).find("betas: element 0 is 1.5"),
            std::string::npos);
  inputErrorOf([] { NpyArray::fromDoubles({std::nan("")}, {1}).toInt64(); });
  inputErrorOf([] { NpyArray::fromDoubles({1e19}, {1}).toInt64(); });
  NpyArray big = NpyArray::fromInt64({0}, {1}, DType::u8);
  std::memset(big.data.data(), 0xFF, 8);
  inputErrorOf([&] { big.toInt64(); });
  EXPECT_EQ(NpyArray::fromDoubles({1, 0, 1}, {3}, DType::b1).toInt64(), (std::vector<int64_t>{1, 0, 1}));

  // Values a dtype cannot hold are refused, not wrapped.
  inputErrorOf([] { NpyArray::fromDoubles({256}, {1}, DType::u1); });
  inputErrorOf([] { NpyArray::fromDoubles({-1}, {1}, DType::u4); });
  inputErrorOf([] { NpyArray::fromDoubles({0.5}, {1}, DType::i4); });
  inputErrorOf([] { NpyArray::fromInt64({-129}, {1}, DType::i1); });
  inputErrorOf([] { NpyArray::fromInt64({4294967296}, {1}, DType::u4); });
  inputErrorOf([] { NpyArray::fromInt64({-1}, {1}, DType::u8); });
  EXPECT_EQ(NpyArray::fromInt64({-7}, {1}, DType::f8).toDoubles(), std::vector<double>{-7.0});
  EXPECT_THROW(NpyArray::fromDoubles({1, 2}, {3}), trj::RuntimeFailure);  // count does not match shape

  Eigen::Matrix<double, 2, 3, Eigen::RowMajor> m;
  m << 1, 2, 3, 4, 5, 6;
  const NpyArray a = NpyArray::fromMatrix(m);
  EXPECT_EQ(a.shape, (std::vector<int64_t>{2, 3}));
  EXPECT_EQ(a.toDoubles(), (std::vector<double>{1, 2, 3, 4, 5, 6}));
  const auto back = trj::parseNpy(trj::serializeNpy(NpyArray::fromMatrix(m.transpose(), DType::f4)), "m").toMatrix();
  EXPECT_EQ(back.rows(), 3);
  EXPECT_TRUE(back.isApprox(m.transpose()));
  EXPECT_NE(inputErrorOf([] { NpyArray::fromDoubles(std::vector<double>(8, 0), {2, 2, 2}).toMatrix("shapedirs"); })
                .find("shapedirs: expected a 2-d array, got float64 (2, 2, 2)"),
            std::string::npos);

  EXPECT_EQ(trj::describe(NpyArray::fromDoubles(std::vector<double>(6890 * 3, 0), {6890, 3})), "float64 (6890, 3)");
  EXPECT_EQ(trj::describe(NpyArray::fromDoubles(std::vector<double>(16, 0), {16}, DType::f4)), "float32 (16,)");
  EXPECT_EQ(trj::describe(NpyArray::fromString("female", false)), "|S6 ()");
  EXPECT_EQ(trj::describe(NpyArray::fromInt64({1, 2}, {1, 2}, DType::u4)), "uint32 (1, 2)");
}

// ---- .npz ---------------------------------------------------------------------------

TEST_F(Npz, ArchivesRoundTripStoredDeflatedAndZip64) {
  const NpzArchive a = sampleArchive();
  for (bool compress : {false, true}) {
    for (bool zip64 : {false, true}) {
      const std::string p = path(std::string("m_") + (compress ? "z" : "s") + (zip64 ? "64" : "32") + ".npz");
      trj::writeNpz(p, a, compress, zip64);
      const NpzArchive b = trj::readNpz(p);
      ASSERT_EQ(b.size(), a.size()) << p;
      for (const auto& [name, arr] : a) {
        ASSERT_EQ(b.count(name), 1u) << p << " " << name;
        expectSame(arr, b.at(name), p + " " + name);
      }
      EXPECT_EQ(b.at("gender").toString(), "female");
      EXPECT_EQ(b.at("gender_bytes").toString(), "male");
      EXPECT_EQ(b.at("mocap_framerate").toDoubles(), std::vector<double>{120.0});
      EXPECT_EQ(b.at("kintree_table").toInt64()[0], 4294967295);
    }
  }
  // An empty archive is valid too.
  trj::writeNpz(path("none.npz"), {}, true, true);
  EXPECT_TRUE(trj::readNpz(path("none.npz")).empty());
  // Written atomically: no temporary file is left beside the outputs.
  for (const auto& f : fs::directory_iterator(dir_))
    EXPECT_EQ(f.path().filename().string().find(".tmp-"), std::string::npos) << f.path();
}

TEST_F(Npz, ContainerLayoutFollowsTheOptions) {
  NpzArchive a;
  a["zeros"] = NpyArray::fromDoubles(std::vector<double>(4096, 0.0), {4096});
  const std::string npy = trj::serializeNpy(a["zeros"]);
  for (bool compress : {false, true}) {
    for (bool zip64 : {false, true}) {
      const std::string p = path("layout.npz");
      trj::writeNpz(p, a, compress, zip64);
      const std::string z = slurp(p);
      const std::string what = std::string(compress ? "deflated" : "stored") + (zip64 ? " zip64" : "");
      ASSERT_EQ(rdle(z, 0, 4), 0x04034b50u) << what;
      EXPECT_EQ(rdle(z, 4, 2), zip64 ? 45u : 20u) << what;
      EXPECT_EQ(rdle(z, 8, 2), compress ? 8u : 0u) << what;
      EXPECT_EQ(rdle(z, 14, 4), bitwiseCrc32(npy)) << what;
      const uint64_t nameLen = rdle(z, 26, 2), extraLen = rdle(z, 28, 2);
      EXPECT_EQ(z.substr(30, nameLen), "zeros.npy");
      // Both sizes are the real ones, in the local header too. Forced ZIP64 is the
      // layout of numpy's savez (zipfile's force_zip64): a ZIP64 extra field in the
      // local header holding both sizes again; the central directory and the end
      // records of an archive this small need no ZIP64.
      const uint64_t packed = rdle(z, 18, 4);
      EXPECT_EQ(rdle(z, 22, 4), npy.size()) << what;
      if (zip64) {
        ASSERT_EQ(extraLen, 20u) << what;
        EXPECT_EQ(rdle(z, 30 + nameLen, 2), 1u) << what;
        EXPECT_EQ(rdle(z, 30 + nameLen + 4, 8), npy.size()) << what;
        EXPECT_EQ(rdle(z, 30 + nameLen + 12, 8), packed) << what;
      } else {
        EXPECT_EQ(extraLen, 0u) << what;
      }
      EXPECT_EQ(z.find(std::string("PK\x06\x06", 4)), std::string::npos) << what;
      const size_t cd = size_t(rdle(z, z.size() - 6, 4));
      ASSERT_EQ(rdle(z, cd, 4), 0x02014b50u) << what;
      EXPECT_EQ(rdle(z, cd + 6, 2), rdle(z, 4, 2)) << what;        // version needed
      EXPECT_EQ(rdle(z, cd + 20, 4), packed) << what;
      EXPECT_EQ(rdle(z, cd + 38, 4), uint64_t(0600) << 16) << what;  // a regular file, rw-------
      if (compress) {
        EXPECT_LT(packed, npy.size() / 10) << what;
      } else {
        EXPECT_EQ(packed, npy.size()) << what;
        EXPECT_EQ(z.substr(30 + nameLen + extraLen, npy.size()), npy) << what;
      }
      EXPECT_EQ(rdle(z, z.size() - 22, 4), 0x06054b50u) << what;
    }
  }
}

TEST_F(Npz, ReadsArchivesOtherToolsWrite) {
  const NpyArray poses = NpyArray::fromDoubles(valuesFor(DType::f8, 2 * 156), {2, 156});
  const NpyArray gender = NpyArray::fromString("male");
  const std::vector<std::pair<std::string, std::string>> members = {
      {"poses.npy", trj::serializeNpy(poses)},
      {"gender.npy", trj::serializeNpy(gender)},
      {"README.txt", "not an array"},
      {"sub/", ""},
      {"__MACOSX/._poses.npy", "\x00\x05\x16\x07"},
  };
  for (ZipStyle style : {ZipStyle::plain, ZipStyle::cpythonZip64, ZipStyle::dataDescriptor, ZipStyle::fullZip64}) {
    for (const std::string comment : {"", "archive comment PK"}) {
      spit(path("other.npz"), handZip(members, style, comment));
      const NpzArchive a = trj::readNpz(path("other.npz"));
      ASSERT_EQ(a.size(), 2u) << int(style);
      expectSame(a.at("poses"), poses);
      EXPECT_EQ(a.at("gender").toString(), "male");
    }
  }
  EXPECT_NE(inputErrorOf([&] { trj::npzEntry(trj::readNpz(path("other.npz")), "trans", "m.npz"); })
                .find("m.npz: missing entry 'trans' (the archive has: gender, poses)"),
            std::string::npos);
  spit(path("twice.npz"), handZip({members[0], members[0]}, ZipStyle::plain));
  EXPECT_NE(inputErrorOf([&] { trj::readNpz(path("twice.npz")); }).find("entry 'poses': appears twice"),
            std::string::npos);
}

// ---- rejection of bad input -----------------------------------------------------------

TEST_F(Npz, ShapeThatDoesNotMatchTheDataNamesBothSizes) {
  const std::string blob = npyBlob("{'descr': '<f8', 'fortran_order': False, 'shape': (100, 156), }", std::string(1200, '\0'));
  spit(path("motion.npz"), handZip({{"poses.npy", blob}}, ZipStyle::cpythonZip64));
  EXPECT_EQ(inputErrorOf([&] { trj::readNpz(path("motion.npz")); }),
            path("motion.npz") + ": entry 'poses': data is 1200 bytes, header says (100, 156) float64 = 124800");
  // Too much data is as wrong as too little.
  const std::string longer = npyBlob("{'descr': '<i4', 'fortran_order': False, 'shape': (2,), }", std::string(12, '\0'));
  EXPECT_NE(inputErrorOf([&] { trj::parseNpy(longer, "x"); }).find("data is 12 bytes, header says (2,) int32 = 8"),
            std::string::npos);
}

TEST_F(Npz, TruncatedNpyDataIsRejected) {
  const std::string full = trj::serializeNpy(NpyArray::fromDoubles(valuesFor(DType::f8, 30), {10, 3}));
  for (size_t cut : {size_t(1), size_t(8), size_t(239)}) {
    spit(path("t.npy"), full.substr(0, full.size() - cut));
    const std::string m = inputErrorOf([&] { trj::readNpy(path("t.npy")); });
    EXPECT_EQ(m.rfind(path("t.npy") + ": ", 0), 0u) << m;
  }
  spit(path("t.npz"), handZip({{"trans.npy", full.substr(0, full.size() - 8)}}, ZipStyle::plain));
  EXPECT_NE(inputErrorOf([&] { trj::readNpz(path("t.npz")); }).find("entry 'trans': data is 232 bytes"),
            std::string::npos);
  // Every truncation of the header itself is caught as well.
  for (size_t n = 0; n < 128; ++n) {
    const std::string m = inputErrorOf([&] { trj::parseNpy(full.substr(0, n), "mem"); });
    EXPECT_EQ(m.rfind("mem: ", 0), 0u) << n << ": " << m;
  }
}

TEST_F(Npz, EveryTruncationOfAnArchiveIsAnInputError) {
  NpzArchive a;
  a["poses"] = NpyArray::fromDoubles(valuesFor(DType::f8, 40), {4, 10});
  a["gender"] = NpyArray::fromString("female");
  for (bool compress : {false, true}) {
    trj::writeNpz(path("full.npz"), a, compress, true);
    const std::string z = slurp(path("full.npz"));
    for (size_t n = 0; n < z.size(); ++n) {
      const std::string m = inputErrorOf([&] { trj::parseNpz(z.substr(0, n), "cut.npz"); });
      ASSERT_EQ(m.rfind("cut.npz: ", 0), 0u) << "length " << n << ": " << m;
    }
  }
  spit(path("cut.npz"), slurp(path("full.npz")).substr(0, 200));
  EXPECT_NE(inputErrorOf([&] { trj::readNpz(path("cut.npz")); }).find("truncated zip archive"), std::string::npos);
}

TEST_F(Npz, EverySingleCorruptByteIsCaughtOrHarmless) {
  NpzArchive a;
  a["poses"] = NpyArray::fromDoubles(valuesFor(DType::f8, 12), {4, 3});
  a["gender"] = NpyArray::fromString("male", false);
  for (bool zip64 : {false, true}) {
    trj::writeNpz(path("ok.npz"), a, false, zip64);
    const std::string z = slurp(path("ok.npz"));
    const size_t dataStart = 30 + rdle(z, 26, 2) + rdle(z, 28, 2);  // the first entry is "gender.npy"
    const size_t dataEnd = dataStart + trj::serializeNpy(a["gender"]).size();
    int caught = 0;
    for (size_t i = 0; i < z.size(); ++i) {
      std::string bad = z;
      bad[i] = char(bad[i] ^ 0x5A);
      try {
        const NpzArchive b = trj::parseNpz(bad, "bad.npz");
        // Undetected means it did not matter (times, versions, attributes...).
        ASSERT_EQ(b.size(), a.size()) << "byte " << i;
        for (const auto& [name, arr] : a) expectSame(arr, b.at(name), "byte " + std::to_string(i));
      } catch (const InputError& e) {
        ++caught;
        const std::string m = e.what();
        ASSERT_EQ(m.rfind("bad.npz: ", 0), 0u) << m;
        if (i >= dataStart && i < dataEnd)  // inside gender.npy's bytes
          EXPECT_EQ(m, "bad.npz: entry 'gender': CRC mismatch (corrupt archive)") << i;
      }
    }
    EXPECT_GT(caught, int(z.size() / 2));
  }
}

TEST_F(Npz, GarbageEmptyAndMissingFiles) {
  std::mt19937 rng(7);
  std::string junk(4096, '\0');
  for (char& c : junk) c = char(rng());
  junk[0] = 'J';
  spit(path("x.npz"), junk);
  EXPECT_EQ(inputErrorOf([&] { trj::readNpz(path("x.npz")); }), path("x.npz") + ": not a zip archive");
  spit(path("x.npy"), junk);
  EXPECT_EQ(inputErrorOf([&] { trj::readNpy(path("x.npy")); }), path("x.npy") + ": not a .npy array (bad magic)");
  spit(path("e.npz"), "");
  EXPECT_NE(inputErrorOf([&] { trj::readNpz(path("e.npz")); }).find("e.npz: empty file"), std::string::npos);
  spit(path("e.npy"), "");
  EXPECT_NE(inputErrorOf([&] { trj::readNpy(path("e.npy")); }).find("e.npy: empty file"), std::string::npos);
  EXPECT_EQ(inputErrorOf([&] { trj::readNpz(path("missing.npz")); }), path("missing.npz") + ": no such file");
  EXPECT_EQ(inputErrorOf([&] { trj::readNpy(path("missing.npy")); }), path("missing.npy") + ": no such file");
  EXPECT_NE(inputErrorOf([&] { trj::readNpz(dir_.string()); }).find("is a folder"), std::string::npos);
  // The wrong kind of file says so.
  trj::writeNpy(path("a.npy"), NpyArray::fromDoubles({1}, {1}));
  EXPECT_NE(inputErrorOf([&] { trj::readNpz(path("a.npy")); }).find("not a zip archive (it is a single .npy array)"),
            std::string::npos);
  trj::writeNpz(path("a.npz"), {{"a", NpyArray::fromDoubles({1}, {1})}});
  EXPECT_NE(inputErrorOf([&] { trj::readNpy(path("a.npz")); }).find("is a zip archive"), std::string::npos);
}

TEST_F(Npz, UnsupportedOrMalformedEntriesNameTheEntry) {
  auto entryError = [&](const std::string& blob) {
    spit(path("x.npz"), handZip({{"poses.npy", blob}}, ZipStyle::cpythonZip64));
    return inputErrorOf([&] { trj::readNpz(path("x.npz")); });
  };
  const std::string pre = path("x.npz") + ": entry 'poses': ";
  const std::string eight(8, '\0');
  EXPECT_EQ(entryError(npyBlob("{'descr': '>f8', 'fortran_order': False, 'shape': (1,), }", eight)),
            pre + "big-endian '>f8' is not supported");
  EXPECT_EQ(entryError(npyBlob("{'descr': '|O', 'fortran_order': False, 'shape': (1,), }", eight)),
            pre + "object arrays ('|O') are not supported: they hold pickled Python objects");
  EXPECT_EQ(entryError("not an npy at all"), pre + "not a .npy array (bad magic)");
  EXPECT_EQ(entryError(std::string("\x80\x04\x95", 3) + "pickle"),
            pre + "is a Python pickle, not a .npy array (pickles are not supported)");
  EXPECT_EQ(entryError(""), pre + "empty, not a .npy array");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"{'descr': '<f2', 'fortran_order': False, 'shape': (1,), }", "dtype '<f2' is not supported"},
      {"{'descr': '<c16', 'fortran_order': False, 'shape': (1,), }", "dtype '<c16' is not supported"},
      {"{'descr': '>U2', 'fortran_order': False, 'shape': (1,), }", "big-endian '>U2'"},
      {"{'descr': [('x', '<f8')], 'fortran_order': False, 'shape': (1,), }", "structured (record) dtypes"},
      {"{'descr': '<f8', 'shape': (1,), }", "no 'fortran_order'"},
      {"{'descr': '<f8', 'fortran_order': False, 'shape': (1,), 'extra': 1}", "unexpected key 'extra'"},
      {"{'descr': '<f8', 'fortran_order': 0, 'shape': (1,), }", "'fortran_order' in the .npy header is not True or False"},
      {"{'descr': '<f8', 'fortran_order': False, 'shape': (-1,), }", "negative dimension"},
      {"{'descr': '<f8', 'fortran_order': False, 'shape': [1], }", "'shape' in the .npy header is not a tuple"},
      {"{'descr': '<f8', 'fortran_order': False, 'shape': (1,) ", "malformed .npy header"},
      {"{'descr': '<f8', 'fortran_order': False, 'shape': (1,), } junk", "unexpected text after the dictionary"},
      {"{'descr': '<f8', 'fortran_order': Nope, 'shape': (1,), }", "unexpected name 'Nope'"},
      {"{'descr': '<f8', 'fortran_order': False, 'shape': ((((((((((1,),),),),),),),),),), }", "nested too deeply"},
  };
  for (const auto& [dict, expect] : cases) {
    const std::string m = entryError(npyBlob(dict, eight));
    EXPECT_EQ(m.rfind(pre, 0), 0u) << m;
    EXPECT_NE(m.find(expect), std::string::npos) << m;
  }
  std::string v4 = npyBlob("{'descr': '<f8', 'fortran_order': False, 'shape': (1,), }", eight);
  v4[6] = 4;
  EXPECT_EQ(entryError(v4), pre + ".npy format version 4.0 is not supported (1.0, 2.0 and 3.0 are)");
  std::string longHeader = npyBlob("{'descr': '<f8', 'fortran_order': False, 'shape': (1,), }", eight);
  longHeader[8] = char(0xFF);
  EXPECT_NE(entryError(longHeader).find("truncated .npy header (it claims"), std::string::npos);
}

TEST_F(Npz, HugeClaimedShapesFailBeforeAllocating) {
  const std::string pre = path("x.npz") + ": entry 'poses': ";
  auto eightBytes = [] { return std::string(8, '\0'); };
  auto entryError = [&](const std::string& shape, const std::string& data) {
    spit(path("x.npz"), handZip({{"poses.npy", npyBlob("{'descr': '<f8', 'fortran_order': False, 'shape': " + shape + ", }", data)}},
                                ZipStyle::plain));
    return inputErrorOf([&] { trj::readNpz(path("x.npz")); });
  };
  EXPECT_EQ(entryError("(1000000, 1000000)", std::string(1000, 'x')),
            pre + "data is 1000 bytes, header says (1000000, 1000000) float64 = 8000000000000");
  EXPECT_EQ(entryError("(4611686018427387904, 4)", ""), pre + "shape (4611686018427387904, 4) float64 is too large");
  EXPECT_EQ(entryError("(99999999999999999999999,)", ""), pre + "shape (99999999999999999999999,) float64 is too large");
  EXPECT_EQ(entryError("(2305843009213693952,)", ""), pre + "shape (2305843009213693952,) float64 is too large");
  std::string dims65 = "(";
  for (int i = 0; i < 65; ++i) dims65 += "1, ";
  EXPECT_EQ(entryError(dims65 + ")", eightBytes()), pre + "shape has 65 dimensions (at most 64)");
}

TEST_F(Npz, CorruptDeflatedEntriesAreCaught) {
  NpzArchive a;
  a["poses"] = NpyArray::fromDoubles(valuesFor(DType::f8, 3000), {1000, 3});
  trj::writeNpz(path("z.npz"), a, true, false);
  const std::string z = slurp(path("z.npz"));
  ASSERT_EQ(rdle(z, 8, 2), 8u);
  const size_t start = 30 + rdle(z, 26, 2) + rdle(z, 28, 2), size = size_t(rdle(z, 18, 4));
  // A flip that only clears a block's "final" bit leaves a stream that runs out
  // without its end marker but inflates to the right bytes: libzip, like numpy's
  // zipfile, accepts that when the size and the CRC-32 match, so it must be harmless.
  int harmless = 0;
  for (size_t at : {start, start + 1, start + size / 3, start + size / 2, start + size - 2}) {
    for (unsigned char mask : {0x01, 0x10, 0xFF}) {
      std::string bad = z;
      bad[at] = char(bad[at] ^ mask);
      spit(path("bad.npz"), bad);
      try {
        expectSame(trj::readNpz(path("bad.npz")).at("poses"), a.at("poses"), "byte " + std::to_string(at));
        ++harmless;
      } catch (const InputError& e) {
        const std::string m = e.what();
        EXPECT_EQ(m.rfind(path("bad.npz") + ": entry 'poses': ", 0), 0u) << m;
        EXPECT_NE(m.find("corrupt"), std::string::npos) << m;
      }
    }
  }
  EXPECT_LE(harmless, 2);
  // A size claim deflate cannot back is refused before anything is allocated.
  std::string huge = z;
  const size_t cd = size_t(rdle(z, z.size() - 6, 4));
  for (int i = 0; i < 4; ++i) huge[cd + 24 + size_t(i)] = char(0xFE);
  spit(path("huge.npz"), huge);
  EXPECT_NE(inputErrorOf([&] { trj::readNpz(path("huge.npz")); }).find("more than deflate can produce"),
            std::string::npos);
}

// ---- NpzReader: typed access to the entries of a known layout --------------------------

TEST_F(Npz, ReaderConvertsCheckedEntries) {
  NpzArchive a;
  std::vector<double> blend(4 * 3 * 2);
  for (size_t i = 0; i < blend.size(); ++i) blend[i] = double(i) + 0.5;
  a["blend"] = NpyArray::fromDoubles(blend, {4, 3, 2}, DType::f4);
  a["trans"] = NpyArray::fromDoubles({1, 2, 3, 4, 5, 6}, {2, 3});
  a["faces"] = NpyArray::fromInt64({0, 1, 2, 2, 1, 3}, {2, 3}, DType::u4);
  a["whole"] = NpyArray::fromDoubles({4, -2}, {2});
  a["rate"] = NpyArray::fromInt64({60}, {1, 1}, DType::i4);
  a["gender"] = NpyArray::fromString("female", false);
  a["empty"] = NpyArray::fromDoubles({}, {0, 3});
  trj::writeNpz(path("r.npz"), a, true);
  const trj::NpzReader npz(path("r.npz"));
  constexpr int64_t any = trj::NpzReader::kAny;

  // (V,3,K) flattens to (3V) x K with row 3v + c = coordinate c of vertex v, exactly.
  const trj::NpzReader::RowMatrix B = npz.matrix("blend", {4, 3, any});
  ASSERT_EQ(B.rows(), 12);
  ASSERT_EQ(B.cols(), 2);
  for (int v = 0; v < 4; ++v)
    for (int c = 0; c < 3; ++c)
      for (int k = 0; k < 2; ++k) EXPECT_EQ(B(3 * v + c, k), double(float(blend[size_t((v * 3 + c) * 2 + k)])));
  EXPECT_EQ(npz.matrix("trans", {{any, 4}, {2, any}}), a["trans"].toMatrix());
  EXPECT_EQ(npz.matrix("empty", {any, 3}).rows(), 0);
  const std::vector<float> f = npz.floats("blend", {4, 3, 2});
  EXPECT_EQ(f[5], 5.5f);
  EXPECT_EQ(npz.integers("faces", {any, 3}), (std::vector<int64_t>{0, 1, 2, 2, 1, 3}));
  EXPECT_EQ(npz.integers("whole", {2}), (std::vector<int64_t>{4, -2}));
  EXPECT_EQ(npz.doubles("whole", {any}), (std::vector<double>{4, -2}));
  EXPECT_EQ(npz.number("rate"), 60.0);
  EXPECT_EQ(npz.text("gender"), "female");
  EXPECT_TRUE(npz.has("rate"));
  EXPECT_FALSE(npz.has("poses"));
  EXPECT_EQ(npz.where("rate"), path("r.npz") + ": entry 'rate'");
  EXPECT_EQ(npz.entries().size(), a.size());
  // The same over an archive already in memory.
  EXPECT_EQ(trj::NpzReader(a, "mem.npz").number("rate"), 60.0);
}

TEST_F(Npz, ReaderErrorsNameFileEntryFoundAndExpected) {
  NpzArchive a;
  std::vector<double> p(4 * 6, 0.0);
  p[9] = std::numeric_limits<double>::infinity();
  a["poses"] = NpyArray::fromDoubles(p, {4, 6});
  a["trans"] = NpyArray::fromDoubles(std::vector<double>(8, 0.0), {4, 2});
  a["flags"] = NpyArray::fromDoubles({1, 0}, {2}, DType::b1);
  a["name"] = NpyArray::fromString("walk");
  a["half"] = NpyArray::fromDoubles({0.5, 1}, {2});
  a["huge"] = NpyArray::fromDoubles({1e300}, {1});
  const trj::NpzReader npz(std::move(a), "m.npz");
  constexpr int64_t any = trj::NpzReader::kAny;
  auto error = [](auto f) { return inputErrorOf(f); };
  EXPECT_EQ(error([&] { npz.matrix("betas", {any, 3}); }),
            "m.npz: missing entry 'betas' (the archive has: flags, half, huge, name, poses, trans)");
  EXPECT_EQ(error([&] { npz.matrix("trans", {4, 3}); }), "m.npz: entry 'trans': has shape (4, 2), expected (4, 3)");
  EXPECT_EQ(error([&] { npz.matrix("trans", {{any, 3}, {any, 6}}); }),
            "m.npz: entry 'trans': has shape (4, 2), expected (any, 3) or (any, 6)");
  EXPECT_EQ(error([&] { npz.matrix("trans", {4, 3}, "(N,3) metres"); }),
            "m.npz: entry 'trans': has shape (4, 2), expected (N,3) metres");
  EXPECT_EQ(error([&] { npz.doubles("trans", {8}); }), "m.npz: entry 'trans': has shape (4, 2), expected (8,)");
  EXPECT_EQ(error([&] { npz.matrix("poses", {4, 6}); }),
            "m.npz: entry 'poses': contains a non-finite value (inf at [1, 3])");
  EXPECT_EQ(error([&] { npz.floats("huge", {1}); }), "m.npz: entry 'huge': contains a non-finite value (1e+300 at [0])");
  EXPECT_EQ(error([&] { npz.doubles("flags", {2}); }), "m.npz: entry 'flags': has dtype bool, expected numbers");
  EXPECT_EQ(error([&] { npz.number("name"); }), "m.npz: entry 'name': has dtype <U4 (a string array), expected numbers");
  EXPECT_EQ(error([&] { npz.integers("half", {2}); }), "m.npz: entry 'half': element 0 is 0.5, expected a whole number");
  EXPECT_EQ(error([&] { npz.number("trans"); }), "m.npz: entry 'trans': has shape (4, 2), expected one number");
  EXPECT_EQ(error([&] { npz.text("trans"); }), "m.npz: entry 'trans': is float64 (4, 2), expected a string ('<U' or '|S')");
  EXPECT_NE(error([&] { trj::NpzReader(path("none.npz")); }).find("none.npz: no such file"), std::string::npos);
}

}  // namespace
