#include "trj/config/json_config.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "trj/core/atomic_file.hpp"

namespace trj {

using nlohmann::json;

ConfigVisitor::ConfigVisitor(Mode mode, json& j, std::string origin, std::string prefix)
    : mode_(mode), json_(j), origin_(std::move(origin)), prefix_(std::move(prefix)) {
  if (mode_ == Mode::write && !json_.is_object()) json_ = json::object();
  if (mode_ == Mode::read && json_.is_null()) json_ = json::object();
  if (mode_ == Mode::read && !json_.is_object()) {
    std::string where = prefix_.empty() ? "" : " '" + prefix_.substr(0, prefix_.size() - 1) + "'";
    throw InputError(origin_, "key" + where + " must be an object, got " + json_.dump());
  }
}

json& ConfigVisitor::child(const std::string& key) {
  known_.push_back(key);
  if (!json_.contains(key)) json_[key] = json::object();
  return json_[key];
}

json* ConfigVisitor::childArray(const std::string& key) {
  known_.push_back(key);
  if (mode_ == Mode::write) return &(json_[key] = json::array());
  auto it = json_.find(key);
  if (it == json_.end()) return nullptr;
  if (!it->is_array()) typeError(key, "an array of objects", *it);
  return &*it;
}

const json* ConfigVisitor::find(const std::string& key) {
  known_.push_back(key);
  if (mode_ != Mode::read) return nullptr;
  auto it = json_.find(key);
  return it == json_.end() ? nullptr : &*it;
}

void ConfigVisitor::typeError(const std::string& key, const char* expected, const json& got) const {
  std::string shown = got.dump();
  if (shown.size() > 40) shown = shown.substr(0, 37) + "...";
  throw InputError(origin_, "key '" + fullKey(key) + "': expected " + expected + ", got " + shown);
}

void ConfigVisitor::checkRange(const std::string& key, double v, const Range& r) const {
  auto fmt = [](double x) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", x);
    return std::string(buf);
  };
  bool below = r.min && (r.minExclusive ? !(v > *r.min) : !(v >= *r.min));
  bool above = r.max && !(v <= *r.max);
  if (below || above || !std::isfinite(v)) {
    std::string want = r.min && r.max ? "in [" + fmt(*r.min) + ", " + fmt(*r.max) + "]"
                       : r.min        ? (r.minExclusive ? "> " : ">= ") + fmt(*r.min)
                       : r.max        ? "<= " + fmt(*r.max)
                                      : "finite";
    throw InputError(origin_, "key '" + fullKey(key) + "': value " + fmt(v) + " is out of range (expected " + want + ")");
  }
}

void ConfigVisitor::field(const std::string& key, bool& value, const char*) {
  if (mode_ == Mode::write) { known_.push_back(key); json_[key] = value; return; }
  if (const json* j = find(key)) {
    if (!j->is_boolean()) typeError(key, "true or false", *j);
    value = j->get<bool>();
  }
}

void ConfigVisitor::field(const std::string& key, int& value, const char* help, Range range) {
  // Read as 64 bits, then refuse what an int cannot hold instead of wrapping it.
  int64_t v = value;
  field(key, v, help, range);
  if (v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max())
    throw InputError(origin_, "key '" + fullKey(key) + "': value " + std::to_string(v) +
                                  " is out of range (expected a 32-bit integer, at most " +
                                  std::to_string(std::numeric_limits<int>::max()) + ")");
  value = int(v);
}

void ConfigVisitor::field(const std::string& key, int64_t& value, const char*, Range range) {
  if (mode_ == Mode::write) { known_.push_back(key); json_[key] = value; return; }
  if (const json* j = find(key)) {
    if (!j->is_number_integer() && !(j->is_number_float() && std::floor(j->get<double>()) == j->get<double>()))
      typeError(key, "an integer", *j);
    // JSON holds integers beyond 64 bits as unsigned or as doubles (1e30): refuse
    // them by name rather than convert with a wrap (or undefined behaviour).
    constexpr double kLimit = 9223372036854775807.0;  // 2^63, as a double
    const bool tooLarge = j->is_number_unsigned() ? j->get<uint64_t>() > uint64_t(std::numeric_limits<int64_t>::max())
                          : j->is_number_float()  ? !(std::fabs(j->get<double>()) < kLimit)
                                                  : false;
    if (tooLarge)
      throw InputError(origin_, "key '" + fullKey(key) + "': value " + j->dump() +
                                    " is out of range (expected a 64-bit integer)");
    value = j->is_number_integer() ? j->get<int64_t>() : int64_t(j->get<double>());
    checkRange(key, double(value), range);
  }
}

void ConfigVisitor::field(const std::string& key, double& value, const char*, Range range) {
  if (mode_ == Mode::write) { known_.push_back(key); json_[key] = value; return; }
  if (const json* j = find(key)) {
    if (!j->is_number()) typeError(key, "a number", *j);
    value = j->get<double>();
    checkRange(key, value, range);
  }
}

void ConfigVisitor::field(const std::string& key, std::string& value, const char*,
                          const std::vector<std::string>& choices) {
  if (mode_ == Mode::write) { known_.push_back(key); json_[key] = value; return; }
  if (const json* j = find(key)) {
    if (!j->is_string()) typeError(key, "a string", *j);
    value = j->get<std::string>();
    if (!choices.empty() && std::find(choices.begin(), choices.end(), value) == choices.end()) {
      std::string list;
      for (const auto& c : choices) list += (list.empty() ? "" : ", ") + c;
      std::string hint = didYouMean(value, choices);
      throw InputError(origin_, "key '" + fullKey(key) + "': '" + value + "' is not one of " + list +
                                    (hint.empty() ? "" : " (did you mean '" + hint + "'?)"));
    }
  }
}


namespace {
/// Reads the list `j` (nullptr: the key is absent, `value` keeps its default) into
/// `value` if it is an array whose elements all pass `isElement`, else calls `fail`.
template <class T, class IsElement, class Fail>
void readList(const json* j, std::vector<T>& value, IsElement isElement, Fail fail) {
  if (!j) return;
  if (!j->is_array()) fail(*j);
  for (const auto& e : *j)
    if (!isElement(e)) fail(*j);
  value = j->get<std::vector<T>>();
}
}  // namespace

void ConfigVisitor::field(const std::string& key, std::vector<std::string>& value, const char*) {
  if (mode_ == Mode::write) { known_.push_back(key); json_[key] = value; return; }
  readList(find(key), value, [](const json& e) { return e.is_string(); },
           [&](const json& j) { typeError(key, "a list of strings", j); });
}

void ConfigVisitor::field(const std::string& key, std::vector<double>& value, const char*) {
  if (mode_ == Mode::write) { known_.push_back(key); json_[key] = value; return; }
  readList(find(key), value, [](const json& e) { return e.is_number(); },
           [&](const json& j) { typeError(key, "a list of numbers", j); });
}

void ConfigVisitor::field(const std::string& key, std::vector<int>& value, const char*) {
  if (mode_ == Mode::write) { known_.push_back(key); json_[key] = value; return; }
  // Each element must fit an int: a larger one is a type error, not a wrap.
  readList(find(key), value,
           [](const json& e) {
             return e.is_number_integer() &&
                    (e.is_number_unsigned() ? e.get<uint64_t>() <= uint64_t(std::numeric_limits<int>::max())
                                            : e.get<int64_t>() >= std::numeric_limits<int>::min() &&
                                                  e.get<int64_t>() <= std::numeric_limits<int>::max());
           },
           [&](const json& j) { typeError(key, "a list of 32-bit integers", j); });
}

void ConfigVisitor::finish() {
  if (mode_ != Mode::read) return;
  for (auto it = json_.begin(); it != json_.end(); ++it) {
    if (std::find(known_.begin(), known_.end(), it.key()) != known_.end()) continue;
    if (!it.key().empty() && it.key()[0] == '_') continue;  // "_comment" keys are allowed
    std::string hint = didYouMean(it.key(), known_);
    throw InputError(origin_, "unknown key '" + fullKey(it.key()) + "'" +
                                  (hint.empty() ? "" : " (did you mean '" + fullKey(hint) + "'?)"));
  }
}

json parseJsonText(const std::string& text, const std::string& origin) {
  try {
    return json::parse(text);
  } catch (const json::parse_error& e) {
    // nlohmann reports a byte offset; turn it into line:column.
    size_t byte = std::min(e.byte, text.size());
    int line = 1, col = 1;
    for (size_t i = 0; i + 1 < byte; ++i) {
      if (text[i] == '\n') line++, col = 1;
      else col++;
    }
    std::string what = e.what();
    auto pos = what.find("syntax error");
    throw InputError(origin + ":" + std::to_string(line) + ":" + std::to_string(col),
                     "invalid JSON: " + (pos == std::string::npos ? what : what.substr(pos)));
  } catch (const json::exception& e) {  // out_of_range: a number beyond double's range (1e999)
    std::string what = e.what();
    const auto pos = what.find("] ");
    throw InputError(origin, "invalid JSON: " + (pos == std::string::npos ? what : what.substr(pos + 2)));
  }
}

json readJsonFile(const std::string& path) { return parseJsonText(readFile(path), path); }

void applyOverride(json& config, const std::string& assignment) {
  auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw UsageError("--set '" + assignment + "': expected key.path=value");
  std::string path = assignment.substr(0, eq), text = assignment.substr(eq + 1);
  json value;
  try {
    value = json::parse(text);
  } catch (const json::parse_error&) {
    value = text;  // bare words are strings
  } catch (const json::exception&) {  // out_of_range: 1e999
    throw UsageError("--set '" + path + "': the number '" + text + "' is out of range");
  }
  // Every config is saved as JSON beside its outputs, which must be UTF-8.
  try {
    (void)json(assignment).dump();
  } catch (const json::type_error&) {
    throw UsageError("--set: '" + json(assignment).dump(-1, ' ', false, json::error_handler_t::replace) +
                     "' is not valid UTF-8 text");
  }
  json* node = &config;
  size_t start = 0;
  while (true) {
    size_t dot = path.find('.', start);
    std::string key = path.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
    if (key.empty()) throw UsageError("--set '" + assignment + "': empty key in '" + path + "'");
    if (!node->is_object()) throw UsageError("--set '" + assignment + "': '" + path.substr(0, start - 1) + "' is not an object");
    if (dot == std::string::npos) {
      (*node)[key] = value;
      return;
    }
    node = &(*node)[key];
    if (node->is_null()) *node = json::object();
    start = dot + 1;
  }
}

std::string didYouMean(const std::string& word, const std::vector<std::string>& candidates) {
  auto distance = [](const std::string& a, const std::string& b) {
    std::vector<size_t> prev(b.size() + 1), cur(b.size() + 1);
    for (size_t j = 0; j <= b.size(); ++j) prev[j] = j;
    for (size_t i = 1; i <= a.size(); ++i) {
      cur[0] = i;
      for (size_t j = 1; j <= b.size(); ++j)
        cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] != b[j - 1])});
      std::swap(prev, cur);
    }
    return prev[b.size()];
  };
  std::string best;
  size_t bestD = std::max<size_t>(2, word.size() / 3) + 1;
  for (const auto& c : candidates) {
    size_t d = distance(word, c);
    if (d < bestD) bestD = d, best = c;
  }
  return best;
}

}  // namespace trj
