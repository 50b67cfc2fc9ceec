// The checks trj makes on a LibTorch archive before LibTorch reads it
// (io/torch_archive.hpp): pickles whose length fields or memo indices claim more than
// the pickle holds are refused by name, so that LibTorch never allocates what a
// corrupt file claims; well-formed pickles of every argument layout pass.
#include <gtest/gtest.h>

#include <sstream>
#include <string>

#include "trj/core/error.hpp"
#include "trj/io/torch_archive.hpp"
#include "trj/io/zip_archive.hpp"

using namespace trj;

namespace {

std::string bytes(std::initializer_list<int> b) {
  std::string s;
  for (int c : b) s.push_back(char(c));
  return s;
}

/// The message checkPickle throws for `pickle`, or "" if it passes.
std::string refusal(const std::string& pickle) {
  try {
    checkPickle(pickle, "t.pt: archive/data.pkl");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

std::string zipOf(const std::vector<std::pair<std::string, std::string>>& members, bool deflate = false) {
  std::vector<ZipWriteMember> ms;
  for (const auto& [name, content] : members) ms.push_back({name, {content}});
  std::ostringstream out;
  writeZip(out, ms, deflate, false, 0);
  return out.str();
}

// {'a': (1, 2.5, u'xyz', b'\x00'), 'b': [True, None]} as protocol 2 writes it, with
// every argument layout LibTorch's pickles use (memo puts, short and long strings).
const std::string kValid =
    bytes({0x80, 2, '}', 'q', 0, '(', 'X', 1, 0, 0, 0, 'a', 'q', 1, '(', 'K', 1, 'G', 0x40, 4, 0, 0, 0, 0, 0, 0, 0x8c,
           3, 'x', 'y', 'z', 'C', 1, 0, 't', 'q', 2, 'X', 1, 0, 0, 0, 'b', ']', 'r', 3, 0, 0, 0, '(', 0x88, 'N', 'e',
           'u', 'h', 1, '0', '.'});

}  // namespace

TEST(TorchArchive, WellFormedPicklesPass) {
  EXPECT_EQ(refusal(kValid), "");
  // Protocol 0's text layouts: lines for integers, globals and memo puts.
  EXPECT_EQ(refusal("(I12\nctorch\nFloatStorage\np0\nl."), "");
  // A protocol 4 frame that fits, and the 8-byte string lengths.
  std::string framed = bytes({0x80, 4, 0x95, 11, 0, 0, 0, 0, 0, 0, 0, 0x8d, 1, 0, 0, 0, 0, 0, 0, 0, 'z', '.'});
  EXPECT_EQ(refusal(framed), "");
}

TEST(TorchArchive, LengthsBeyondThePickleAreRefusedBeforeAnythingIsRead) {
  // The fuzzing finding (tests/data/fuzz/checkpoint/huge-pickle-string.pt): a
  // BINUNICODE length of 1.7 GB in a pickle of a few KB.
  const std::string huge = bytes({0x80, 2, 'X', 0x02, 0x00, 0x69, 0x65, 'a', 'b', '.'});
  EXPECT_EQ(refusal(huge),
            "t.pt: archive/data.pkl: not a valid pickle: BINUNICODE of 1701380098 bytes, 3 remain at byte 2");
  EXPECT_NE(refusal(bytes({0x80, 4, 0x8e, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, '.'})).find("BINBYTES8 of"),
            std::string::npos);
  EXPECT_NE(refusal(bytes({0x80, 4, 0x95, 100, 0, 0, 0, 0, 0, 0, 0, '.'})).find("FRAME of 100 bytes"), std::string::npos);
  EXPECT_NE(refusal(bytes({'C', 9, 'a', '.'})).find("SHORT_BINBYTES of 9 bytes, 2 remain"), std::string::npos);
  EXPECT_NE(refusal(bytes({0x8b, 0xff, 0xff, 0xff, 0xff, '.'})).find("LONG4 with a negative length"), std::string::npos);
  EXPECT_NE(refusal(bytes({'J', 1, 2})).find("BININT needs 4 bytes, 2 remain"), std::string::npos);
}

TEST(TorchArchive, MemoIndicesBeyondThePickleAreRefused) {
  // LibTorch reserves memo room for the index it is given: 4 G entries here.
  EXPECT_NE(refusal(bytes({']', 'r', 0xff, 0xff, 0xff, 0xff, '.'})).find("LONG_BINPUT memo index 4294967295"),
            std::string::npos);
  EXPECT_NE(refusal("]p99999999999999999999\n.").find("PUT memo index"), std::string::npos);
  EXPECT_NE(refusal("]p1x\n.").find("PUT's index is not a number"), std::string::npos);
}

TEST(TorchArchive, MalformedOpcodeStreamsAreRefused) {
  EXPECT_NE(refusal("").find("ends before its STOP opcode at byte 0"), std::string::npos);
  EXPECT_NE(refusal(bytes({0x80, 2, 'N'})).find("ends before its STOP opcode at byte 3"), std::string::npos);
  EXPECT_NE(refusal(bytes({0x80, 2, 0xff, '.'})).find("unknown opcode 0xff at byte 2"), std::string::npos);
  EXPECT_NE(refusal(bytes({0x80, 9, '.'})).find("protocol 9"), std::string::npos);
  EXPECT_NE(refusal("ctorch\nFloatStorage").find("GLOBAL's line has no end"), std::string::npos);
}

TEST(TorchArchive, OpcodesThatTakeMoreThanTheStackHoldsAreRefused) {
  // LibTorch's unpickler reads an empty stack's top (a crash found by fuzzing):
  // each opcode's needs are checked against the stack's height, above the last MARK.
  EXPECT_NE(refusal("0.").find("POP needs 1 item on the stack, finds 0 at byte 0"), std::string::npos) << refusal("0.");
  EXPECT_NE(refusal("N(0.").find("POP needs 1 item on the stack above the last MARK, finds 0"), std::string::npos);
  EXPECT_NE(refusal("Na.").find("APPEND needs 2 items"), std::string::npos);
  EXPECT_NE(refusal("N1.").find("POP_MARK without a MARK"), std::string::npos);
  EXPECT_NE(refusal("(Nu.").find("SETITEMS with nothing below its MARK"), std::string::npos);
  EXPECT_NE(refusal("}(Nu.").find("SETITEMS with an odd number of items"), std::string::npos);
  EXPECT_NE(refusal("(o.").find("OBJ without a class"), std::string::npos);
  EXPECT_NE(refusal(".").find("STOP needs 1 item"), std::string::npos);
  EXPECT_NE(refusal("(.").find("STOP needs 1 item on the stack above the last MARK"), std::string::npos);
  EXPECT_EQ(refusal("(NNt."), "");
  EXPECT_EQ(refusal("}(NNNNu."), "");
}

TEST(TorchArchive, ArchivesAreCheckedMemberByMember) {
  EXPECT_NO_THROW(checkTorchArchive(zipOf({{"archive/data.pkl", kValid}, {"archive/data/0", std::string(16, 'x')}}),
                                    "t.pt"));
  try {
    checkTorchArchive(zipOf({{"archive/data/0", "abcd"}, {"archive/code/m.py.debug_pkl", bytes({'X', 9, 0, 0, 0, '.'})}}),
                      "t.pt");
    ADD_FAILURE() << "a debug pickle with a bad length passed";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("t.pt: archive/code/m.py.debug_pkl: not a valid pickle: BINUNICODE", 0), 0u)
        << e.what();
  }
  // LibTorch deflates its TorchScript code records: deflated pickles are read and checked too.
  EXPECT_NO_THROW(checkTorchArchive(zipOf({{"archive/data.pkl", kValid + std::string(200, 'a')}}, true), "t.pt"));
  EXPECT_THROW(checkTorchArchive(zipOf({{"archive/data.pkl", std::string(200, 'a')}}, true), "t.pt"), InputError);
  EXPECT_THROW(checkTorchArchive("not a zip", "t.pt"), InputError);
  EXPECT_THROW(checkTorchArchive(zipOf({}), "t.pt"), InputError);
}
