#include "trj/eval/tables.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <map>
#include <sstream>
#include <utility>

#include "trj/core/atomic_file.hpp"
#include "trj/core/error.hpp"

namespace trj {

namespace {

const char* const kAll = "all";
const char* const kWhere = "evaluation results";

std::string fixed(double x, int decimals) {
  if (!std::isfinite(x)) return "-";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, x);
  return buf;
}

std::string precise(double x) {
  if (!std::isfinite(x)) return "";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.10g", x);
  return buf;
}

std::string markdownCell(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '|') out += '\\';
    out += (c == '\n' || c == '\r') ? ' ' : c;
  }
  return out;
}

std::string csvField(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

// The values a table prints; "-" / empty when undefined.
struct Shown {
  std::string l2v, l2j, l2n, jitter;
};

Shown shown(const MethodResult* r) {
  if (!r || r->values.frames <= 0) return {"-", "-", "-", "-"};
  const MetricValues& v = r->values;
  return {fixed(v.l2v_cm, 2), fixed(v.l2j, 3), v.normalSamples > 0 ? fixed(v.l2n_deg, 2) : "-",
          v.jitterRatio ? fixed(*v.jitterRatio, 2) : "-"};
}

// Results indexed by (method, category), with each method's "all" pooled in.
class ResultIndex {
 public:
  explicit ResultIndex(const std::vector<MethodResult>& results) {
    for (const MethodResult& r : results) {
      if (r.method.empty()) throw InputError(kWhere, "a result has no method name");
      if (r.category.empty())
        throw InputError(kWhere, "a result of method '" + r.method + "' has no category");
      if (r.category == kAll)
        throw InputError(kWhere, "category name 'all' is reserved for the pooled results");
      if (!cells_.emplace(std::make_pair(r.method, r.category), r).second)
        throw InputError(kWhere, "two results for method '" + r.method + "' and category '" +
                                     r.category + "'");
      addName(methods_, r.method);
      addName(categories_, r.category);
    }
    for (const std::string& m : methods_) {
      MethodResult pooled;
      pooled.method = m;
      pooled.category = kAll;
      MetricsAggregator agg;
      for (const std::string& c : categories_)
        if (const MethodResult* r = find(m, c)) {
          agg.add(r->values);
          pooled.sequences += r->sequences;
          pooled.frames += r->frames;
        }
      pooled.values = agg.result();
      cells_.emplace(std::make_pair(m, std::string(kAll)), std::move(pooled));
    }
  }

  const std::vector<std::string>& methods() const { return methods_; }
  const std::vector<std::string>& categories() const { return categories_; }

  const MethodResult* find(const std::string& method, const std::string& category) const {
    auto it = cells_.find({method, category});
    return it == cells_.end() ? nullptr : &it->second;
  }

  // The categories of a method in table order, then "all".
  std::vector<const MethodResult*> rowsOf(const std::string& method) const {
    std::vector<const MethodResult*> rows;
    for (const std::string& c : categories_)
      if (const MethodResult* r = find(method, c)) rows.push_back(r);
    rows.push_back(find(method, kAll));
    return rows;
  }

 private:
  static void addName(std::vector<std::string>& names, const std::string& n) {
    for (const std::string& x : names)
      if (x == n) return;
    names.push_back(n);
  }

  std::vector<std::string> methods_, categories_;
  std::map<std::pair<std::string, std::string>, MethodResult> cells_;
};

std::string categoryTable(const ResultIndex& idx, const std::string& category) {
  std::ostringstream out;
  out << "### " << markdownCell(category) << "\n\n"
      << "| method | L2-V (cm) | L2-J | L2-N (deg) | jitter ratio | sequences | frames |\n"
      << "| --- | ---: | ---: | ---: | ---: | ---: | ---: |\n";
  for (const std::string& m : idx.methods()) {
    const MethodResult* r = idx.find(m, category);
    const Shown s = shown(r);
    out << "| " << markdownCell(m) << " | " << s.l2v << " | " << s.l2j << " | " << s.l2n << " | "
        << s.jitter << " | " << (r ? std::to_string(r->sequences) : "-") << " | "
        << (r ? std::to_string(r->frames) : "-") << " |\n";
  }
  return out.str();
}

// A "### <title>" table: rows = methods, one column per entry of `columns`, each
// cell "L2-V / L2-J / L2-N / jitter ratio" of cell(method, column) ("-" if null).
std::string cellTable(const std::string& title, const std::string& note, const std::vector<std::string>& methods,
                      const std::vector<std::string>& columns,
                      const std::function<const MethodResult*(const std::string&, const std::string&)>& cell) {
  std::ostringstream out;
  out << "### " << title << "\n\n"
      << "Each cell: L2-V (cm) / L2-J / L2-N (deg) / jitter ratio" << (note.empty() ? "" : ", " + note) << ".\n\n"
      << "| method |";
  for (const std::string& c : columns) out << " " << markdownCell(c) << " |";
  out << "\n| --- |";
  for (size_t i = 0; i < columns.size(); ++i) out << " --- |";
  out << "\n";
  for (const std::string& m : methods) {
    out << "| " << markdownCell(m) << " |";
    for (const std::string& c : columns) {
      const Shown s = shown(cell(m, c));
      out << " " << s.l2v << " / " << s.l2j << " / " << s.l2n << " / " << s.jitter << " |";
    }
    out << "\n";
  }
  return out.str();
}

const std::vector<std::string>& setOrder() {
  static const std::vector<std::string> order = {"identity", "range sweeps", "motion capture", "pose coverage",
                                                 "named motions"};
  return order;
}

// Each method's results pooled per evaluation set, in setOrder(); empty when every
// category is a named motion (the table would repeat "all").
std::vector<MethodResult> pooledBySet(const ResultIndex& idx) {
  bool other = false;
  for (const std::string& c : idx.categories()) other |= evaluationSet(c) != "named motions";
  std::vector<MethodResult> out;
  if (!other) return out;
  for (const std::string& m : idx.methods())
    for (const std::string& set : setOrder()) {
      MethodResult pooled;
      pooled.method = m;
      pooled.category = "set:" + set;
      MetricsAggregator agg;
      for (const std::string& c : idx.categories())
        if (const MethodResult* r = idx.find(m, c); r && evaluationSet(c) == set) {
          agg.add(r->values);
          pooled.sequences += r->sequences;
          pooled.frames += r->frames;
        }
      if (pooled.sequences == 0) continue;
      pooled.values = agg.result();
      out.push_back(std::move(pooled));
    }
  return out;
}

std::string setTable(const ResultIndex& idx) {
  const std::vector<MethodResult> pooled = pooledBySet(idx);
  if (pooled.empty()) return "";
  std::vector<std::string> columns;
  for (const std::string& set : setOrder())
    for (const MethodResult& r : pooled)
      if (r.category == "set:" + set) {
        columns.push_back(set);
        break;
      }
  auto cell = [&](const std::string& m, const std::string& set) -> const MethodResult* {
    for (const MethodResult& r : pooled)
      if (r.method == m && r.category == "set:" + set) return &r;
    return nullptr;
  };
  return cellTable("by evaluation set", "pooled over the set's categories", idx.methods(), columns, cell);
}

std::string combinedTable(const ResultIndex& idx) {
  std::vector<std::string> columns = idx.categories();
  columns.push_back(kAll);
  return cellTable("all categories", "", idx.methods(), columns,
                   [&](const std::string& m, const std::string& c) { return idx.find(m, c); });
}

std::string driftTable(const ResultIndex& idx, const std::string& category) {
  size_t windows = 0;
  int windowSize = -1;  // -1: none seen, 0: they differ
  for (const std::string& m : idx.methods())
    if (const MethodResult* r = idx.find(m, category); r && r->values.frames > 0) {
      windows = std::max(windows, r->values.drift_cm.size());
      int w = r->values.windowSize;
      windowSize = windowSize == -1 || windowSize == w ? w : 0;
    }
  std::ostringstream out;
  out << "### drift: " << markdownCell(category) << "\n\n";
  if (windowSize > 0)
    out << "L2-V (cm) by window; window k holds frames [" << windowSize << "k, " << windowSize
        << "(k+1)).\n\n";
  else
    out << "L2-V (cm) by window index (the methods' window sizes differ).\n\n";
  out << "| method |";
  for (size_t k = 0; k < windows; ++k) out << " " << k << " |";
  out << "\n| --- |";
  for (size_t k = 0; k < windows; ++k) out << " ---: |";
  out << "\n";
  for (const std::string& m : idx.methods()) {
    const MethodResult* r = idx.find(m, category);
    out << "| " << markdownCell(m) << " |";
    for (size_t k = 0; k < windows; ++k) {
      bool has = r && r->values.frames > 0 && k < r->values.drift_cm.size() &&
                 r->values.driftFrames[k] > 0;
      out << " " << (has ? fixed(r->values.drift_cm[k], 2) : "-") << " |";
    }
    out << "\n";
  }
  return out.str();
}

}  // namespace

std::string evaluationSet(const std::string& category) {
  if (category == "identity") return "identity";
  if (category.rfind("sweep_", 0) == 0) return "range sweeps";
  if (category.rfind("mocap_", 0) == 0) return "motion capture";
  if (category == "coverage") return "pose coverage";
  return "named motions";
}

std::string evaluationSetTableMarkdown(const std::vector<MethodResult>& results) {
  return setTable(ResultIndex(results));
}

std::vector<MethodResult> pooledOverCategories(const std::vector<MethodResult>& results) {
  ResultIndex idx(results);
  std::vector<MethodResult> pooled;
  for (const std::string& m : idx.methods()) pooled.push_back(*idx.find(m, kAll));
  return pooled;
}

std::string categoryTableMarkdown(const std::vector<MethodResult>& results,
                                  const std::string& category) {
  return categoryTable(ResultIndex(results), category);
}

std::string combinedTableMarkdown(const std::vector<MethodResult>& results) {
  return combinedTable(ResultIndex(results));
}

std::string driftTableMarkdown(const std::vector<MethodResult>& results,
                               const std::string& category) {
  return driftTable(ResultIndex(results), category);
}

std::string resultsMarkdown(const std::vector<MethodResult>& results) {
  ResultIndex idx(results);
  std::string out;
  for (const std::string& c : idx.categories()) out += categoryTable(idx, c) + "\n";
  out += categoryTable(idx, kAll) + "\n";
  out += combinedTable(idx);
  if (std::string sets = setTable(idx); !sets.empty()) out += "\n" + sets;
  return out;
}

std::string resultsCsv(const std::vector<MethodResult>& results) {
  ResultIndex idx(results);
  std::ostringstream out;
  out << "method,category,sequences,frames,l2v_cm,l2j,l2n_deg,jitter_ratio,jitter_pred_cm,"
         "jitter_gt_cm,normal_samples,degenerate_normals\n";
  std::vector<const MethodResult*> rows;
  for (const std::string& m : idx.methods())
    for (const MethodResult* r : idx.rowsOf(m)) rows.push_back(r);
  const std::vector<MethodResult> sets = pooledBySet(idx);
  for (const MethodResult& r : sets) rows.push_back(&r);
  for (const MethodResult* r : rows) {
    const MetricValues& v = r->values;
    const bool any = v.frames > 0;
    out << csvField(r->method) << ',' << csvField(r->category) << ',' << r->sequences << ',' << r->frames << ','
        << (any ? precise(v.l2v_cm) : "") << ',' << (any ? precise(v.l2j) : "") << ','
        << (v.normalSamples > 0 ? precise(v.l2n_deg) : "") << ',' << (v.jitterRatio ? precise(*v.jitterRatio) : "")
        << ',' << (v.jitterSamples > 0 ? precise(v.jitterPred_cm) : "") << ','
        << (v.jitterSamples > 0 ? precise(v.jitterGt_cm) : "") << ',' << v.normalSamples << ','
        << v.degenerateNormals << '\n';
  }
  return out.str();
}

std::string driftCsv(const std::vector<MethodResult>& results) {
  ResultIndex idx(results);
  std::ostringstream out;
  out << "method,category,window,first_frame,frames,l2v_cm\n";
  for (const std::string& m : idx.methods())
    for (const MethodResult* r : idx.rowsOf(m)) {
      const MetricValues& v = r->values;
      for (size_t k = 0; k < v.drift_cm.size(); ++k) {
        if (v.driftFrames[k] <= 0) continue;
        out << csvField(r->method) << ',' << csvField(r->category) << ',' << k << ','
            << long(k) * v.windowSize << ',' << v.driftFrames[k] << ','
            << precise(v.drift_cm[k]) << '\n';
      }
    }
  return out.str();
}

std::vector<std::string> writeResultTables(const std::string& folder,
                                           const std::vector<MethodResult>& results) {
  ResultIndex idx(results);
  std::string drift;
  for (const std::string& c : idx.categories()) drift += driftTable(idx, c) + "\n";
  drift += driftTable(idx, kAll);
  // Build every text before writing any, so that bad results leave no file behind.
  const std::vector<std::pair<std::string, std::string>> files = {
      {"metrics.md", resultsMarkdown(results)},
      {"metrics.csv", resultsCsv(results)},
      {"drift.md", drift},
      {"drift.csv", driftCsv(results)}};
  std::vector<std::string> paths;
  for (const auto& [name, text] : files) {
    std::string path = (std::filesystem::path(folder) / name).string();
    writeFileAtomic(path, text);
    paths.push_back(path);
  }
  return paths;
}

}  // namespace trj
