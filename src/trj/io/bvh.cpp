#include "trj/io/bvh.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <sstream>
#include <string_view>
#include <unordered_map>

#include "trj/core/atomic_file.hpp"
#include "trj/core/error.hpp"

namespace trj {

const char* bvhChannelName(BvhChannel c) {
  switch (c) {
    case BvhChannel::Xposition: return "Xposition";
    case BvhChannel::Yposition: return "Yposition";
    case BvhChannel::Zposition: return "Zposition";
    case BvhChannel::Xrotation: return "Xrotation";
    case BvhChannel::Yrotation: return "Yrotation";
    case BvhChannel::Zrotation: return "Zrotation";
  }
  return "?";
}

int Bvh::numChannels() const {
  int n = 0;
  for (const BvhJoint& j : joints) n += int(j.channels.size());
  return n;
}

int Bvh::find(const std::string& name) const {
  for (size_t i = 0; i < joints.size(); ++i)
    if (joints[i].name == name) return int(i);
  return -1;
}

Skeleton Bvh::skeleton() const {
  Skeleton s;
  for (const BvhJoint& j : joints) {
    s.names.push_back(j.name);
    s.parents.push_back(j.parent);
  }
  return s;
}

bool isRotationChannel(BvhChannel c) { return int(c) >= int(BvhChannel::Xrotation); }
int channelAxis(BvhChannel c) { return int(c) % 3; }

namespace {

bool isSpace(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v'; }

bool iequals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i)
    if (std::tolower(static_cast<unsigned char>(a[i])) != std::tolower(static_cast<unsigned char>(b[i])))
      return false;
  return true;
}

bool istartsWith(std::string_view s, std::string_view prefix) {
  return s.size() >= prefix.size() && iequals(s.substr(0, prefix.size()), prefix);
}

// A token as it appears in an error message: at most 40 characters, control and
// non-ASCII bytes shown as '?', so binary garbage cannot mangle the message.
std::string show(std::string_view s) {
  std::string out;
  for (size_t i = 0; i < s.size() && i < 40; ++i) {
    unsigned char c = static_cast<unsigned char>(s[i]);
    out += (c >= 32 && c < 127) ? char(c) : '?';
  }
  if (s.size() > 40) out += "...";
  return out;
}

bool parseNumber(std::string_view s, double& v) {
  const char* b = s.data();
  const char* e = b + s.size();
  if (b != e && *b == '+') ++b;
  auto r = std::from_chars(b, e, v);
  return r.ec == std::errc() && r.ptr == e;
}

std::string formatNumber(double v) {
  char buf[64];
  auto r = std::to_chars(buf, buf + sizeof(buf), v);
  return std::string(buf, r.ptr);
}

// Cursor over the text that hands out whitespace-separated tokens ('{' and '}' are
// tokens of their own) and counts lines (LF, CRLF and lone CR all end a line).
class Lexer {
 public:
  struct Token {
    std::string_view text;
    int line = 0;
    bool eof() const { return text.empty(); }
  };

  explicit Lexer(const std::string& text) : s_(text) {
    if (s_.compare(0, 3, "\xEF\xBB\xBF") == 0) pos_ = 3;  // UTF-8 byte-order mark
  }

  Token next() {
    skipSpace();
    Token t;
    t.line = line_;
    if (pos_ >= s_.size()) return t;
    size_t start = pos_;
    if (s_[pos_] == '{' || s_[pos_] == '}') {
      ++pos_;
    } else {
      while (pos_ < s_.size() && !isSpace(s_[pos_]) && s_[pos_] != '{' && s_[pos_] != '}') ++pos_;
    }
    t.text = std::string_view(s_).substr(start, pos_ - start);
    return t;
  }

  /// The rest of the current line, trimmed, without consuming the line break.
  std::string_view restOfLine() {
    size_t start = pos_;
    while (pos_ < s_.size() && s_[pos_] != '\n' && s_[pos_] != '\r') ++pos_;
    std::string_view v = std::string_view(s_).substr(start, pos_ - start);
    while (!v.empty() && isSpace(v.front())) v.remove_prefix(1);
    while (!v.empty() && isSpace(v.back())) v.remove_suffix(1);
    return v;
  }

  /// Consumes one line break if the cursor is on one. Returns false at the end.
  bool nextLine() {
    if (pos_ >= s_.size()) return false;
    if (s_[pos_] == '\r') {
      ++pos_;
      if (pos_ < s_.size() && s_[pos_] == '\n') ++pos_;
      ++line_;
    } else if (s_[pos_] == '\n') {
      ++pos_;
      ++line_;
    }
    return pos_ < s_.size();
  }

  int line() const { return line_; }
  bool atEnd() const { return pos_ >= s_.size(); }

 private:
  void skipSpace() {
    while (pos_ < s_.size() && isSpace(s_[pos_])) {
      if (s_[pos_] == '\n' || s_[pos_] == '\r') {
        nextLine();
      } else {
        ++pos_;
      }
    }
  }

  const std::string& s_;
  size_t pos_ = 0;
  int line_ = 1;
};

class Parser {
 public:
  Parser(const std::string& text, const std::string& where) : text_(text), where_(where), lex_(text) {}

  Bvh run() {
    for (size_t i = 0; i < text_.size(); ++i)
      if (text_[i] == '\0')
        throw InputError(where_, "not a text file (NUL byte at offset " + std::to_string(i) + ")");
    clip_.source = where_;
    parseHierarchy();
    parseMotion();
    return std::move(clip_);
  }

 private:
  struct Block {
    int joint;
    bool endSite;
    int line;
    bool hasOffset = false;
    bool hasChannels = false;
    Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  };

  [[noreturn]] void fail(int line, const std::string& what) const {
    throw InputError(where_ + ":" + std::to_string(line), what);
  }

  std::string blockName(const Block& b) const {
    return b.endSite ? "End Site of '" + clip_.joints[size_t(b.joint)].name + "'"
                     : "'" + clip_.joints[size_t(b.joint)].name + "'";
  }

  double readNumber(const char* what) {
    Lexer::Token t = lex_.next();
    if (t.eof()) fail(t.line, std::string("file ends where ") + what + " was expected");
    double v = 0;
    if (!parseNumber(t.text, v)) fail(t.line, std::string(what) + ": '" + show(t.text) + "' is not a number");
    if (!std::isfinite(v)) fail(t.line, std::string(what) + ": '" + show(t.text) + "' is not finite");
    return v;
  }

  void openJoint(const Lexer::Token& kw, int parent) {
    std::string_view name = lex_.restOfLine();
    bool braceDone = false;
    if (!name.empty() && name.back() == '{') {
      name.remove_suffix(1);
      while (!name.empty() && isSpace(name.back())) name.remove_suffix(1);
      braceDone = true;
    }
    if (name.empty()) fail(kw.line, std::string(parent < 0 ? "ROOT" : "JOINT") + " without a name");
    // A brace in a name makes the file ambiguous: written again, "ROOT a {" followed by
    // "{" reads as another hierarchy (found by fuzzing: tests/data/fuzz/bvh/brace-in-name.bvh).
    if (name.find_first_of("{}") != std::string_view::npos)
      fail(kw.line, "joint name '" + show(name) + "' contains a brace");
    std::string n(name);
    auto it = nameLine_.find(n);
    if (it != nameLine_.end())
      fail(kw.line, "joint name '" + show(name) + "' is used twice (first at line " + std::to_string(it->second) + ")");
    nameLine_[n] = kw.line;
    BvhJoint j;
    j.name = n;
    j.parent = parent;
    // A joint without a CHANNELS line has no columns, starting here (found by
    // fuzzing: it kept firstChannel 0; tests/data/fuzz/bvh/joint-without-channels.bvh).
    j.firstChannel = numChannels_;
    clip_.joints.push_back(j);
    if (!braceDone) expectOpenBrace("'" + show(name) + "'");
    stack_.push_back(Block{int(clip_.joints.size()) - 1, false, kw.line});
  }

  void expectOpenBrace(const std::string& after) {
    Lexer::Token t = lex_.next();
    if (t.text != "{")
      fail(t.line, "expected '{' after " + after + ", found " + (t.eof() ? "the end of the file" : "'" + show(t.text) + "'"));
  }

  void parseHierarchy() {
    Lexer::Token t = lex_.next();
    if (t.eof()) fail(t.line, "empty file (expected HIERARCHY)");
    if (!iequals(t.text, "HIERARCHY"))
      fail(t.line, "expected HIERARCHY at the start of a BVH file, found '" + show(t.text) + "'");
    bool rootSeen = false;
    for (;;) {
      t = lex_.next();
      if (t.eof()) {
        if (!stack_.empty())
          fail(t.line, "file ends inside " + blockName(stack_.back()) + " opened at line " +
                           std::to_string(stack_.back().line) + " (unbalanced braces or truncated file)");
        if (!rootSeen) fail(t.line, "no ROOT in the hierarchy");
        fail(t.line, "missing MOTION section after the hierarchy");
      }
      std::string_view kw = t.text;
      if (stack_.empty()) {
        if (rootSeen) {
          if (iequals(kw, "MOTION")) return;
          if (iequals(kw, "ROOT")) fail(t.line, "a second ROOT: only one skeleton per file is supported");
          if (kw == "}") fail(t.line, "unbalanced braces: '}' without a matching '{'");
          fail(t.line, "expected MOTION after the hierarchy, found '" + show(kw) + "'");
        }
        if (!iequals(kw, "ROOT")) {
          if (kw == "}" || kw == "{") fail(t.line, "unbalanced braces: '" + show(kw) + "' before ROOT");
          fail(t.line, "expected ROOT, found '" + show(kw) + "'");
        }
        rootSeen = true;
        openJoint(t, -1);
        continue;
      }
      Block& top = stack_.back();
      if (iequals(kw, "JOINT")) {
        if (top.endSite) fail(t.line, "an End Site cannot have child joints (unbalanced braces?)");
        openJoint(t, top.joint);
      } else if (iequals(kw, "End")) {
        Lexer::Token site = lex_.next();
        if (!iequals(site.text, "Site"))
          fail(site.line, "expected 'Site' after 'End', found '" + show(site.text) + "'");
        if (top.endSite) fail(t.line, "End Site inside an End Site (unbalanced braces?)");
        int joint = top.joint;
        expectOpenBrace("End Site");
        stack_.push_back(Block{joint, true, t.line});
      } else if (iequals(kw, "OFFSET")) {
        if (top.hasOffset) fail(t.line, blockName(top) + " has a second OFFSET");
        for (int c = 0; c < 3; ++c) top.offset[c] = readNumber("OFFSET value");
        top.hasOffset = true;
      } else if (iequals(kw, "CHANNELS")) {
        if (top.endSite) fail(t.line, "an End Site has no CHANNELS");
        if (top.hasChannels) fail(t.line, blockName(top) + " has a second CHANNELS line");
        // The frames' columns follow the joints depth-first, each joint's before its
        // children's; a CHANNELS line after a child would put its columns after them.
        if (size_t(top.joint) + 1 < clip_.joints.size())
          fail(t.line, "CHANNELS of " + blockName(top) + " come after its child joint '" +
                           clip_.joints[size_t(top.joint) + 1].name + "' (a joint's CHANNELS line comes before its children)");
        parseChannels(top);
      } else if (kw == "}") {
        if (!top.hasOffset)
          fail(t.line, blockName(top) + " (opened at line " + std::to_string(top.line) + ") has no OFFSET");
        BvhJoint& j = clip_.joints[size_t(top.joint)];
        if (top.endSite)
          j.endSites.push_back(top.offset);
        else
          j.offset = top.offset;
        stack_.pop_back();
      } else if (iequals(kw, "MOTION")) {
        fail(t.line, "MOTION inside the hierarchy: " + blockName(top) + " opened at line " +
                         std::to_string(top.line) + " is not closed (unbalanced braces)");
      } else if (iequals(kw, "ROOT")) {
        fail(t.line, "ROOT inside " + blockName(top) + " (unbalanced braces?)");
      } else if (kw == "{") {
        fail(t.line, "unexpected '{' (unbalanced braces)");
      } else {
        fail(t.line, "unknown keyword '" + show(kw) + "' (expected JOINT, End Site, OFFSET, CHANNELS or '}')");
      }
    }
  }

  void parseChannels(Block& top) {
    Lexer::Token t = lex_.next();
    int n = -1;
    {
      auto r = std::from_chars(t.text.data(), t.text.data() + t.text.size(), n);
      if (t.eof() || r.ec != std::errc() || r.ptr != t.text.data() + t.text.size() || n < 0 || n > 6)
        fail(t.line, "CHANNELS count '" + show(t.text) + "' is not a number from 0 to 6");
    }
    BvhJoint& j = clip_.joints[size_t(top.joint)];
    static const BvhChannel all[] = {BvhChannel::Xposition, BvhChannel::Yposition, BvhChannel::Zposition,
                                     BvhChannel::Xrotation, BvhChannel::Yrotation, BvhChannel::Zrotation};
    for (int i = 0; i < n; ++i) {
      Lexer::Token c = lex_.next();
      int found = -1;
      for (int k = 0; k < 6; ++k)
        if (iequals(c.text, bvhChannelName(all[k]))) found = k;
      if (found < 0)
        fail(c.line, "CHANNELS of '" + j.name + "' declares " + std::to_string(n) + " channels but '" +
                         (c.eof() ? std::string("end of file") : show(c.text)) + "' (number " +
                         std::to_string(i + 1) + ") is not one of Xposition Yposition Zposition Xrotation Yrotation Zrotation");
      for (BvhChannel prev : j.channels)
        if (prev == all[found]) fail(c.line, "CHANNELS of '" + j.name + "' lists " + bvhChannelName(prev) + " twice");
      j.channels.push_back(all[found]);
    }
    j.firstChannel = numChannels_;
    numChannels_ += n;
    top.hasChannels = true;
  }

  void parseMotion() {
    int motionLine = lex_.line();
    Lexer::Token t = lex_.next();
    if (t.eof()) fail(t.line, "MOTION section has no 'Frames:' line");
    std::string_view valueText;
    int framesLine = t.line;
    if (istartsWith(t.text, "Frames:")) {
      valueText = t.text.substr(7);
      if (valueText.empty()) {
        Lexer::Token v = lex_.next();
        valueText = v.text;
      }
    } else {
      fail(t.line, "expected 'Frames:' after MOTION, found '" + show(t.text) + "'");
    }
    long long declared = -1;
    {
      auto r = std::from_chars(valueText.data(), valueText.data() + valueText.size(), declared);
      if (valueText.empty() || r.ec != std::errc() || r.ptr != valueText.data() + valueText.size() || declared < 0)
        fail(framesLine, "Frames: '" + show(valueText) + "' is not a non-negative whole number");
    }
    t = lex_.next();
    if (!iequals(t.text, "Frame"))
      fail(t.line, "expected 'Frame Time:' after the Frames line, found " +
                       (t.eof() ? std::string("the end of the file") : "'" + show(t.text) + "'"));
    Lexer::Token timeTok = lex_.next();
    if (!istartsWith(timeTok.text, "Time:"))
      fail(timeTok.line, "expected 'Frame Time:', found 'Frame " + show(timeTok.text) + "'");
    valueText = timeTok.text.substr(5);
    int timeLine = timeTok.line;
    if (valueText.empty()) {
      Lexer::Token v = lex_.next();
      valueText = v.text;
      timeLine = v.line;
    }
    double ft = 0;
    if (!parseNumber(valueText, ft) || !std::isfinite(ft) || ft <= 0)
      fail(timeLine, "Frame Time '" + show(valueText) + "' is not a positive number of seconds");
    clip_.frameTime = ft;
    std::string_view rest = lex_.restOfLine();
    if (!rest.empty())
      fail(lex_.line(), "unexpected '" + show(rest) + "' after the frame time (frame values start on the next line)");

    const int C = numChannels_;
    if (C == 0 && declared > 0) fail(motionLine, "the hierarchy declares no channels, so there is nothing to animate");
    // Never trust the declared count for the allocation: each value takes at
    // least two bytes of text.
    std::vector<double> data;
    if (C > 0) {
      size_t bound = text_.size() / (2 * size_t(C)) + 1;
      data.reserve(size_t(std::min<long long>(declared, (long long)bound)) * size_t(C));
    }
    long long count = 0;
    int lastLine = lex_.line();
    while (lex_.nextLine()) {
      int line = lex_.line();
      std::string_view l = lex_.restOfLine();
      lastLine = line;
      if (l.empty()) continue;
      // Count the values first so a wrong count is reported as such.
      int n = 0;
      for (size_t i = 0; i < l.size();) {
        while (i < l.size() && isSpace(l[i])) ++i;
        if (i >= l.size()) break;
        ++n;
        while (i < l.size() && !isSpace(l[i])) ++i;
      }
      ++count;
      if (count > declared)
        fail(line, "more frame lines than 'Frames: " + std::to_string(declared) + "' (line " +
                       std::to_string(framesLine) + ") declares");
      if (n != C)
        fail(line, "frame " + std::to_string(count) + " has " + std::to_string(n) + " values, expected " +
                       std::to_string(C) + " (one per channel in the hierarchy)");
      int k = 0;
      for (size_t i = 0; i < l.size();) {
        while (i < l.size() && isSpace(l[i])) ++i;
        if (i >= l.size()) break;
        size_t start = i;
        while (i < l.size() && !isSpace(l[i])) ++i;
        std::string_view tok = l.substr(start, i - start);
        double v = 0;
        ++k;
        if (!parseNumber(tok, v))
          fail(line, "frame " + std::to_string(count) + ", value " + std::to_string(k) + ": '" + show(tok) +
                         "' is not a number");
        if (!std::isfinite(v))
          fail(line, "frame " + std::to_string(count) + ", value " + std::to_string(k) + ": '" + show(tok) +
                         "' is not finite (NaN or infinity)");
        data.push_back(v);
      }
    }
    if (count < declared)
      fail(lastLine, "'Frames: " + std::to_string(declared) + "' (line " + std::to_string(framesLine) +
                         ") but only " + std::to_string(count) + " frame lines follow (truncated file?)");
    clip_.frames.resize(Eigen::Index(count), C);
    if (count > 0 && C > 0) std::copy(data.begin(), data.end(), clip_.frames.data());
  }

  const std::string& text_;
  std::string where_;
  Lexer lex_;
  Bvh clip_;
  std::vector<Block> stack_;
  std::unordered_map<std::string, int> nameLine_;
  int numChannels_ = 0;
};

void checkStructure(const Bvh& clip) {
  TRJ_ASSERT(!clip.joints.empty(), "BVH clip has no joints");
  TRJ_ASSERT(clip.joints[0].parent == -1, "BVH joint 0 must be the root");
  std::vector<int> chain{0};  // ancestors of the previous joint, itself included
  int channels = int(clip.joints[0].channels.size());
  TRJ_ASSERT(clip.joints[0].firstChannel == 0, "BVH root's firstChannel must be 0");
  for (size_t j = 1; j < clip.joints.size(); ++j) {
    int p = clip.joints[j].parent;
    TRJ_ASSERT(p >= 0 && p < int(j), "BVH joint '" + clip.joints[j].name + "' must come after its parent");
    while (!chain.empty() && chain.back() != p) chain.pop_back();
    TRJ_ASSERT(!chain.empty(), "BVH joints are not in depth-first order at '" + clip.joints[j].name + "'");
    chain.push_back(int(j));
    TRJ_ASSERT(clip.joints[j].firstChannel == channels,
               "BVH joint '" + clip.joints[j].name + "' has firstChannel out of sequence");
    channels += int(clip.joints[j].channels.size());
  }
  TRJ_ASSERT(clip.frames.rows() == 0 || clip.frames.cols() == channels,
             "BVH frames have " + std::to_string(clip.frames.cols()) + " columns, the joints " +
                 std::to_string(channels) + " channels");
}

}  // namespace

Bvh parseBvh(const std::string& text, const std::string& where) { return Parser(text, where).run(); }

Bvh readBvh(const std::string& path) { return parseBvh(readFile(path), path); }

std::string formatBvh(const Bvh& clip) {
  checkStructure(clip);
  const std::string where = clip.source.empty() ? std::string("BVH clip") : clip.source;
  if (!std::isfinite(clip.frameTime) || clip.frameTime <= 0)
    throw RuntimeFailure(where + ": frame time " + formatNumber(clip.frameTime) + " is not a positive number");
  auto vec = [&](const Eigen::Vector3d& v, const std::string& what) {
    if (!v.allFinite()) throw RuntimeFailure(where + ": " + what + " is not finite");
    return formatNumber(v.x()) + " " + formatNumber(v.y()) + " " + formatNumber(v.z());
  };
  const int J = clip.numJoints();
  std::vector<std::vector<int>> children(static_cast<size_t>(J));
  for (int j = 1; j < J; ++j) children[size_t(clip.joints[size_t(j)].parent)].push_back(j);

  std::string out = "HIERARCHY\n";
  // Iterative depth-first walk: (joint, state) where state 0 = open, 1 = close.
  std::vector<std::pair<int, int>> stack{{0, 0}};
  std::vector<int> depth(static_cast<size_t>(J), 0);
  while (!stack.empty()) {
    auto [j, state] = stack.back();
    stack.pop_back();
    const BvhJoint& b = clip.joints[size_t(j)];
    std::string ind(static_cast<size_t>(depth[size_t(j)]), '\t');
    if (state == 1) {
      for (const Eigen::Vector3d& e : b.endSites)
        out += ind + "\tEnd Site\n" + ind + "\t{\n" + ind + "\t\tOFFSET " + vec(e, "End Site of '" + b.name + "'") +
               "\n" + ind + "\t}\n";
      out += ind + "}\n";
      continue;
    }
    out += ind + (j == 0 ? "ROOT " : "JOINT ") + b.name + "\n" + ind + "{\n";
    out += ind + "\tOFFSET " + vec(b.offset, "OFFSET of '" + b.name + "'") + "\n";
    out += ind + "\tCHANNELS " + std::to_string(b.channels.size());
    for (BvhChannel c : b.channels) out += std::string(" ") + bvhChannelName(c);
    out += "\n";
    stack.push_back({j, 1});
    const std::vector<int>& ch = children[size_t(j)];
    for (auto it = ch.rbegin(); it != ch.rend(); ++it) {
      depth[size_t(*it)] = depth[size_t(j)] + 1;
      stack.push_back({*it, 0});
    }
  }
  out += "MOTION\nFrames: " + std::to_string(clip.numFrames()) + "\nFrame Time: " + formatNumber(clip.frameTime) + "\n";
  for (Eigen::Index f = 0; f < clip.frames.rows(); ++f) {
    for (Eigen::Index c = 0; c < clip.frames.cols(); ++c) {
      double v = clip.frames(f, c);
      if (!std::isfinite(v))
        throw RuntimeFailure(where + ": frame " + std::to_string(f) + ", channel " + std::to_string(c) +
                             " is not finite");
      if (c) out += ' ';
      out += formatNumber(v);
    }
    out += '\n';
  }
  return out;
}

void writeBvh(const std::string& path, const Bvh& clip) { writeFileAtomic(path, formatBvh(clip)); }

}  // namespace trj
