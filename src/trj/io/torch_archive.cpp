#include "trj/io/torch_archive.hpp"

#include <cstdint>
#include <cstdio>
#include <vector>

#include "trj/core/error.hpp"
#include "trj/io/little_endian.hpp"
#include "trj/io/zip_archive.hpp"

namespace trj {

namespace {

/// How an opcode's argument is laid out (Python's pickletools.py, protocols 0-5).
enum class Arg {
  none,
  fixed1,  ///< one byte
  fixed2,
  fixed4,
  fixed8,
  len1,  ///< a 1-byte length, then that many bytes
  len4,  ///< a 4-byte little-endian length (unsigned, or signed where `signedLength`)
  len8,
  line,   ///< text up to a newline
  line2,  ///< two such lines
  memo4,  ///< a 4-byte memo index
  memoLine,
  proto,  ///< the protocol number, one byte
  unknown,
};

struct Opcode {
  Arg arg = Arg::unknown;
  bool signedLength = false;
  const char* name = "";
};

/// Every opcode of pickle protocols 0 to 5 by its byte.
const Opcode& opcode(unsigned char c) {
  static const auto table = [] {
    static Opcode t[256];
    auto set = [](unsigned char c, Arg a, const char* name, bool s = false) { t[c] = {a, s, name}; };
    // no argument
    for (const auto& [c, name] : std::initializer_list<std::pair<unsigned char, const char*>>{
             {'(', "MARK"},        {'.', "STOP"},         {'0', "POP"},          {'1', "POP_MARK"},
             {'2', "DUP"},         {'N', "NONE"},         {'Q', "BINPERSID"},    {'R', "REDUCE"},
             {'a', "APPEND"},      {'b', "BUILD"},        {'d', "DICT"},         {'}', "EMPTY_DICT"},
             {'e', "APPENDS"},     {'l', "LIST"},         {']', "EMPTY_LIST"},   {'o', "OBJ"},
             {'s', "SETITEM"},     {'t', "TUPLE"},        {')', "EMPTY_TUPLE"},  {'u', "SETITEMS"},
             {0x81, "NEWOBJ"},     {0x85, "TUPLE1"},      {0x86, "TUPLE2"},      {0x87, "TUPLE3"},
             {0x88, "NEWTRUE"},    {0x89, "NEWFALSE"},    {0x8f, "EMPTY_SET"},   {0x90, "ADDITEMS"},
             {0x91, "FROZENSET"},  {0x92, "NEWOBJ_EX"},   {0x93, "STACK_GLOBAL"}, {0x94, "MEMOIZE"},
             {0x97, "NEXT_BUFFER"}, {0x98, "READONLY_BUFFER"}})
      set(c, Arg::none, name);
    set('K', Arg::fixed1, "BININT1");
    set('h', Arg::fixed1, "BINGET");
    set('q', Arg::fixed1, "BINPUT");
    set(0x82, Arg::fixed1, "EXT1");
    set('M', Arg::fixed2, "BININT2");
    set(0x83, Arg::fixed2, "EXT2");
    set('J', Arg::fixed4, "BININT");
    set(0x84, Arg::fixed4, "EXT4");
    set('G', Arg::fixed8, "BINFLOAT");
    set('U', Arg::len1, "SHORT_BINSTRING");
    set('C', Arg::len1, "SHORT_BINBYTES");
    set(0x8c, Arg::len1, "SHORT_BINUNICODE");
    set(0x8a, Arg::len1, "LONG1");
    set('T', Arg::len4, "BINSTRING", true);
    set(0x8b, Arg::len4, "LONG4", true);
    set('B', Arg::len4, "BINBYTES");
    set('X', Arg::len4, "BINUNICODE");
    set(0x8d, Arg::len8, "BINUNICODE8");
    set(0x8e, Arg::len8, "BINBYTES8");
    set(0x96, Arg::len8, "BYTEARRAY8");
    set(0x95, Arg::fixed8, "FRAME");  // the frame's length: checked below like a len8
    set('I', Arg::line, "INT");
    set('L', Arg::line, "LONG");
    set('F', Arg::line, "FLOAT");
    set('S', Arg::line, "STRING");
    set('V', Arg::line, "UNICODE");
    set('P', Arg::line, "PERSID");
    set('g', Arg::line, "GET");
    set('c', Arg::line2, "GLOBAL");
    set('i', Arg::line2, "INST");
    set('j', Arg::memo4, "LONG_BINGET");
    set('r', Arg::memo4, "LONG_BINPUT");
    set('p', Arg::memoLine, "PUT");
    set(0x80, Arg::proto, "PROTO");
    return t;
  }();
  return table[c];
}

std::string hexByte(unsigned char c) {
  char s[8];
  std::snprintf(s, sizeof s, "0x%02x", c);
  return s;
}

/// The pickle machine's stack, by height only: LibTorch's unpickler takes the items
/// an opcode needs without looking whether they are there (an empty stack is a
/// crash), so every opcode's needs are checked here, with Python's rule that an
/// opcode sees only the items above the last MARK.
class StackModel {
 public:
  /// Applies opcode `c`'s effect; returns "" or what is wrong.
  std::string apply(unsigned char c, const char* name) {
    switch (c) {
      case '(': marks_.push_back(height_); return "";
      case '.': return take(name, 1, 0);
      case '0': return take(name, 1, 0);                              // POP
      case '1': return toMark(name, 0, false);                        // POP_MARK
      case '2': return take(name, 1, 2);                              // DUP
      case 'q': case 'r': case 'p': case 0x94: case 0x98: return take(name, 1, 1);  // puts, READONLY_BUFFER
      case 'Q': case 0x85: return take(name, 1, 1);                   // BINPERSID, TUPLE1
      case 0x86: return take(name, 2, 1);                             // TUPLE2
      case 0x87: return take(name, 3, 1);                             // TUPLE3
      case 'a': case 'b': return take(name, 2, 1);                    // APPEND, BUILD: one item onto the one below
      case 's': return take(name, 3, 1);                              // SETITEM
      case 'R': case 0x81: case 0x93: return take(name, 2, 1);        // REDUCE, NEWOBJ, STACK_GLOBAL
      case 0x92: return take(name, 3, 1);                             // NEWOBJ_EX
      case 't': case 'l': case 'd': case 0x91: return toMark(name, 1, c == 'd');  // TUPLE, LIST, DICT, FROZENSET
      case 'e': case 0x90: return intoBelowMark(name, false);         // APPENDS, ADDITEMS
      case 'u': return intoBelowMark(name, true);                     // SETITEMS
      case 'i': return toMark(name, 1, false);                        // INST
      case 'o': {                                                     // OBJ: the class first, then its arguments
        if (marks_.empty() || height_ == marks_.back()) return std::string(name) + " without a class after its MARK";
        return toMark(name, 1, false);
      }
      case 0x80: case 0x95: return "";                                // PROTO, FRAME
      default: ++height_; return "";                                  // every other opcode pushes one item
    }
  }

 private:
  uint64_t above() const { return height_ - (marks_.empty() ? 0 : marks_.back()); }
  std::string take(const char* name, uint64_t n, uint64_t push) {
    if (above() < n)
      return std::string(name) + " needs " + std::to_string(n) + " item" + (n == 1 ? "" : "s") +
             " on the stack" + (marks_.empty() ? "" : " above the last MARK") + ", finds " + std::to_string(above());
    height_ += push;
    height_ -= n;
    return "";
  }
  /// Pops down to the last MARK (an even number of items if `pairs`), pushes `push`.
  std::string toMark(const char* name, uint64_t push, bool pairs) {
    if (marks_.empty()) return std::string(name) + " without a MARK";
    if (pairs && above() % 2 != 0) return std::string(name) + " with an odd number of items (keys without values)";
    height_ = marks_.back() + push;
    marks_.pop_back();
    return "";
  }
  /// APPENDS, SETITEMS, ADDITEMS: the items above the MARK go into the one below it.
  std::string intoBelowMark(const char* name, bool pairs) {
    if (marks_.empty()) return std::string(name) + " without a MARK";
    const uint64_t below = marks_.back() - (marks_.size() > 1 ? marks_[marks_.size() - 2] : 0);
    if (below < 1) return std::string(name) + " with nothing below its MARK to add to";
    return toMark(name, 0, pairs);
  }
  uint64_t height_ = 0;
  std::vector<uint64_t> marks_;
};

}  // namespace

void checkPickle(std::string_view p, const std::string& where) {
  const auto* bytes = reinterpret_cast<const unsigned char*>(p.data());
  const uint64_t size = p.size();
  uint64_t i = 0;
  auto fail = [&](uint64_t at, const std::string& what) {
    throw InputError(where, "not a valid pickle: " + what + " at byte " + std::to_string(at));
  };
  // The position just past the newline that ends the line starting at `from`.
  auto lineEnd = [&](uint64_t from, const char* name) {
    const size_t nl = p.find('\n', from);
    if (nl == std::string_view::npos) fail(from, std::string(name) + "'s line has no end");
    return uint64_t(nl) + 1;
  };
  auto checkMemo = [&](uint64_t at, uint64_t index, const char* name) {
    // Indices are given out in order, one per PUT, so a real one is smaller than the
    // pickle is long; LibTorch reserves room for the index it is given.
    if (index >= size) fail(at, std::string(name) + " memo index " + std::to_string(index) + " beyond the pickle's size");
  };
  StackModel stack;
  while (true) {
    if (i >= size) fail(i, "ends before its STOP opcode");
    const uint64_t at = i;
    const unsigned char c = bytes[i++];
    const Opcode& op = opcode(c);
    if (op.arg != Arg::unknown) {
      const std::string wrong = stack.apply(c, op.name);
      if (!wrong.empty()) fail(at, wrong);
    }
    const uint64_t left = size - i;
    auto need = [&](uint64_t n) {
      if (n > left)
        fail(at, std::string(op.name) + " needs " + std::to_string(n) + " bytes, " + std::to_string(left) + " remain");
    };
    // A payload of `n` bytes after a length field of `field` bytes (already `need`ed).
    auto payload = [&](uint64_t field, uint64_t n) {
      if (n > left - field)
        fail(at, std::string(op.name) + " of " + std::to_string(n) + " bytes, " + std::to_string(left - field) + " remain");
      i += field + n;
    };
    switch (op.arg) {
      case Arg::unknown:
        fail(at, "unknown opcode " + hexByte(c));
        break;
      case Arg::none:
        if (c == '.') return;
        break;
      case Arg::fixed1: need(1), i += 1; break;
      case Arg::fixed2: need(2), i += 2; break;
      case Arg::fixed4: need(4), i += 4; break;
      case Arg::fixed8:
        need(8);
        if (c == 0x95) {  // a frame's opcodes follow its length: the length must fit
          const uint64_t frame = little_endian::loadU64(bytes + i);
          if (frame > left - 8)
            fail(at, "FRAME of " + std::to_string(frame) + " bytes, " + std::to_string(left - 8) + " remain");
        }
        i += 8;
        break;
      case Arg::len1:
        need(1);
        payload(1, bytes[i]);
        break;
      case Arg::len4: {
        need(4);
        const uint32_t n = little_endian::loadU32(bytes + i);
        if (op.signedLength && n > 0x7fffffffu) fail(at, std::string(op.name) + " with a negative length");
        payload(4, n);
        break;
      }
      case Arg::len8: {
        need(8);
        payload(8, little_endian::loadU64(bytes + i));
        break;
      }
      case Arg::line: i = lineEnd(i, op.name); break;
      case Arg::line2: i = lineEnd(lineEnd(i, op.name), op.name); break;
      case Arg::memo4:
        need(4);
        checkMemo(at, little_endian::loadU32(bytes + i), op.name);
        i += 4;
        break;
      case Arg::memoLine: {
        const uint64_t end = lineEnd(i, op.name);
        uint64_t index = 0;
        for (uint64_t k = i; k + 1 < end; ++k) {
          if (bytes[k] < '0' || bytes[k] > '9') fail(at, "PUT's index is not a number");
          index = index * 10 + (bytes[k] - '0');
          if (index >= size) break;
        }
        checkMemo(at, index, op.name);
        i = end;
        break;
      }
      case Arg::proto:
        need(1);
        if (bytes[i] > 5) fail(at, "protocol " + std::to_string(bytes[i]) + " (at most 5 exists)");
        i += 1;
        break;
    }
  }
}

void checkTorchArchive(std::string_view bytes, const std::string& where) {
  const ZipReader zip(bytes, where);
  zip.checkConsistent();
  if (zip.members().empty()) throw InputError(where, "an empty archive");
  for (const ZipMember& m : zip.members()) {
    const std::string memberWhere = where + ": " + m.name;
    // Stored or deflated (LibTorch deflates the TorchScript code records), with sizes
    // an archive this long can hold: what LibTorch allocates per record is bounded.
    zip.checkMember(m, memberWhere);
    const auto endsWith = [&](std::string_view suffix) {
      return m.name.size() >= suffix.size() && m.name.compare(m.name.size() - suffix.size(), suffix.size(), suffix) == 0;
    };
    if (endsWith(".pkl") || endsWith(".debug_pkl")) checkPickle(zip.read(m, memberWhere), memberWhere);
  }
}

}  // namespace trj
