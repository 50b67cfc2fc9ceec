#include "trj/eval/study.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "trj/core/atomic_file.hpp"
#include "trj/core/error.hpp"
#include "trj/eval/experiment.hpp"
#include "trj/render/plot.hpp"

namespace fs = std::filesystem;

namespace trj {

void StudyLevel::visit(ConfigVisitor& v) {
  v.field("name", name, "the level's name (folders, tables)");
  v.field("experiment_set", experiment_set, "overrides of the experiment config (key=value)");
  v.field("dataset_set", dataset_set, "overrides of the dataset config (key=value)");
  v.field("train_set", train_set, "overrides of every train config (key=value)");
  v.field("x", x, "position on the plot's x axis");
  if (!v.reading()) return;
  if (name.empty()) throw InputError(v.origin(), "key '" + v.fullKey("name") + "' is required");
  for (char c : name)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '.' && c != '-')
      throw InputError(v.origin(), "key '" + v.fullKey("name") + "': '" + name +
                                       "' may hold only letters, digits, '.' and '-' (it names folders)");
}

void StudyFactor::visit(ConfigVisitor& v) {
  v.field("name", name, "the factor's name (a table column)");
  v.sections("levels", levels);
  if (!v.reading()) return;
  if (name.empty()) throw InputError(v.origin(), "key '" + v.fullKey("name") + "' is required");
  if (levels.empty()) throw InputError(v.origin(), "key '" + v.fullKey("levels") + "' needs at least one level");
  for (size_t i = 0; i < levels.size(); ++i)
    for (size_t j = 0; j < i; ++j)
      if (levels[i].name == levels[j].name)
        throw InputError(v.origin(), "key '" + v.fullKey("levels") + "': two levels are called '" + levels[i].name + "'");
}

void StudyConfig::visit(ConfigVisitor& v) {
  v.field("out", out, "study folder");
  v.field("experiment", experiment, "the base experiment config file");
  v.sections("factors", factors);
  v.field("seeds", seeds, "training seeds: one run per cell and seed");
  v.field("splits", splits, "splits evaluated and summarised (train, val, test)");
  v.field("reference", reference, "method compared with: column 'L2-V / reference' on the last split");
  v.field("plot_factor", plot_factor, "factor whose levels' x is the plot's x (empty: no plot)");
  v.field("plot_split", plot_split, "split plotted");
  if (!v.reading()) return;
  if (experiment.empty()) throw InputError(v.origin(), "key 'experiment' is required");
  if (seeds.empty()) throw InputError(v.origin(), "key 'seeds' needs at least one seed");
  for (int s : seeds)
    if (s < 0) throw InputError(v.origin(), "key 'seeds': seed " + std::to_string(s) + " is negative");
  if (splits.empty()) throw InputError(v.origin(), "key 'splits' needs at least one split");
  for (size_t i = 0; i < factors.size(); ++i)
    for (size_t j = 0; j < i; ++j)
      if (factors[i].name == factors[j].name)
        throw InputError(v.origin(), "key 'factors': two factors are called '" + factors[i].name + "'");
  if (!plot_factor.empty()) {
    auto f = std::find_if(factors.begin(), factors.end(), [&](const StudyFactor& x) { return x.name == plot_factor; });
    if (f == factors.end()) throw InputError(v.origin(), "key 'plot_factor': no factor is called '" + plot_factor + "'");
    for (const auto& level : f->levels)
      if (!std::isfinite(level.x))
        throw InputError(v.origin(), "key 'plot_factor': level '" + level.name + "' of '" + plot_factor + "' has no 'x'");
    if (std::find(splits.begin(), splits.end(), plot_split) == splits.end())
      throw InputError(v.origin(), "key 'plot_split': '" + plot_split + "' is not one of 'splits'");
  }
}

namespace {

SeedSpread spread(const std::vector<double>& values) {
  SeedSpread s;
  s.values = values;
  double sum = 0;
  for (double x : values)
    if (std::isfinite(x)) { sum += x; s.n++; }
  if (s.n == 0) return s;
  s.mean = sum / s.n;
  double ss = 0;
  for (double x : values)
    if (std::isfinite(x)) ss += (x - s.mean) * (x - s.mean);
  s.sd = s.n > 1 ? std::sqrt(ss / (s.n - 1)) : 0.0;
  return s;
}

// Unweighted mean of `metric` over the method's rows whose category `keep`s;
// NaN when there is none (or none has the value).
template <typename Keep, typename Metric>
double meanOver(const std::vector<MethodResult>& rows, const std::string& method, Keep keep, Metric metric) {
  double sum = 0;
  int n = 0;
  for (const auto& r : rows) {
    if (r.method != method || !keep(r.category)) continue;
    std::optional<double> v = metric(r.values);
    if (v && std::isfinite(*v)) { sum += *v; n++; }
  }
  return n ? sum / n : std::numeric_limits<double>::quiet_NaN();
}

bool isMotion(const std::string& category) { return evaluationSet(category) == "named motions"; }
bool isMocap(const std::string& category) { return evaluationSet(category) == "motion capture"; }
std::optional<double> l2vOf(const MetricValues& m) { return m.l2v_cm; }
std::optional<double> jitterOf(const MetricValues& m) { return m.jitterRatio; }

std::string meanSd(const SeedSpread& s, int decimals) {
  if (s.n == 0) return "-";
  char buf[64];
  if (s.n > 1) std::snprintf(buf, sizeof buf, "%.*f ± %.*f", decimals, s.mean, decimals, s.sd);
  else std::snprintf(buf, sizeof buf, "%.*f", decimals, s.mean);
  return buf;
}

std::string cellFolder(const std::vector<std::string>& levels) {
  std::string name;
  for (const auto& l : levels) name += (name.empty() ? "" : "_") + l;
  return name.empty() ? "base" : name;
}

std::string joined(const std::vector<std::string>& parts, const std::string& sep) {
  std::string s;
  for (const auto& p : parts) s += (s.empty() ? "" : sep) + p;
  return s;
}

}  // namespace

std::vector<StudyRow> summariseCell(const std::vector<std::string>& levels,
                                    const std::vector<std::map<std::string, std::vector<MethodResult>>>& runs,
                                    const std::vector<std::string>& splits) {
  std::vector<std::string> methods;
  for (const auto& run : runs)
    for (const auto& [split, rows] : run)
      for (const auto& r : rows)
        if (std::find(methods.begin(), methods.end(), r.method) == methods.end()) methods.push_back(r.method);
  std::vector<StudyRow> out;
  for (const auto& method : methods) {
    StudyRow row;
    row.levels = levels;
    row.method = method;
    auto perSeed = [&](const std::string& split, auto keep, auto metric) {
      std::vector<double> values;
      for (const auto& run : runs) {
        auto it = run.find(split);
        values.push_back(it == run.end() ? std::numeric_limits<double>::quiet_NaN()
                                         : meanOver(it->second, method, keep, metric));
      }
      return spread(values);
    };
    for (const auto& split : splits) {
      row.l2v[split] = perSeed(split, isMotion, l2vOf);
      row.jitter[split] = perSeed(split, isMotion, jitterOf);
    }
    row.mocapL2v = perSeed(splits.back(), isMocap, l2vOf);
    row.mocapJitter = perSeed(splits.back(), isMocap, jitterOf);
    size_t windows = 0;
    for (const auto& run : runs) {
      auto it = run.find(splits.back());
      if (it == run.end()) continue;
      for (const auto& r : it->second)
        if (r.method == method && isMotion(r.category)) {
          windows = std::max(windows, r.values.drift_cm.size());
          if (!r.values.drift_cm.empty()) row.driftWindow = r.values.windowSize;
        }
    }
    for (size_t k = 0; k < windows; ++k)
      row.drift.push_back(perSeed(splits.back(), isMotion, [k](const MetricValues& m) -> std::optional<double> {
        if (k < m.drift_cm.size()) return m.drift_cm[k];
        return std::nullopt;
      }));
    out.push_back(row);
  }
  return out;
}

std::string studyMarkdown(const StudyConfig& config, const std::vector<StudyRow>& rows) {
  const std::string& last = config.splits.back();
  const bool mocap = std::any_of(rows.begin(), rows.end(), [](const StudyRow& r) { return r.mocapL2v.n > 0; });
  std::ostringstream s;
  s << "L2-V (cm): mean over the motions, then mean ± sd over " << config.seeds.size() << " seed"
    << (config.seeds.size() == 1 ? "" : "s") << " (" << joined([&] {
         std::vector<std::string> v;
         for (int x : config.seeds) v.push_back(std::to_string(x));
         return v;
       }(), ", ") << "); jitter: prediction's over the ground truth's.\n\n";
  // Both tables start with the cell's levels and the method.
  auto headCells = [&] {
    s << "|";
    for (const auto& f : config.factors) s << " " << f.name << " |";
    s << " method |";
  };
  auto rowCells = [&](const StudyRow& r) {
    s << "|";
    for (const auto& l : r.levels) s << " " << l << " |";
    s << " " << r.method << " |";
  };
  auto fixed2 = [](double x) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.2f", x);
    return std::string(buf);
  };
  headCells();
  for (const auto& split : config.splits) s << " L2-V " << split << " |";
  s << " jitter " << last << " |";
  if (mocap) s << " mocap L2-V " << last << " | mocap jitter " << last << " |";
  if (!config.reference.empty()) s << " L2-V " << last << " / " << config.reference << " |";
  s << "\n|";
  const size_t columns = config.factors.size() + 2 + config.splits.size() + (mocap ? 2 : 0) + !config.reference.empty();
  for (size_t i = 0; i < columns; ++i) s << " --- |";
  s << "\n";
  for (const auto& r : rows) {
    rowCells(r);
    for (const auto& split : config.splits) s << " " << meanSd(r.l2v.at(split), 2) << " |";
    s << " " << meanSd(r.jitter.at(last), 2) << " |";
    if (mocap) s << " " << meanSd(r.mocapL2v, 2) << " | " << meanSd(r.mocapJitter, 2) << " |";
    if (!config.reference.empty()) {
      auto ref = std::find_if(rows.begin(), rows.end(), [&](const StudyRow& x) {
        return x.levels == r.levels && x.method == config.reference;
      });
      const SeedSpread& mine = r.l2v.at(last);
      if (ref == rows.end() || ref->l2v.at(last).n == 0 || mine.n == 0 || ref->l2v.at(last).mean <= 0) {
        s << " - |";
      } else {
        s << " " << fixed2(mine.mean / ref->l2v.at(last).mean) << " |";
      }
    }
    s << "\n";
  }
  size_t windows = 0;
  int window = 0;
  for (const auto& r : rows)
    if (r.drift.size() > windows) windows = r.drift.size(), window = r.driftWindow;
  if (windows < 2) return s.str();
  s << "\nL2-V (cm) on the " << last << " bodies by window of " << window
    << " frames (the error's growth along a sequence), mean over the motions and seeds:\n\n";
  headCells();
  for (size_t k = 0; k < windows; ++k) s << " " << k << " |";
  s << "\n|";
  for (size_t i = 0; i < config.factors.size() + 1; ++i) s << " --- |";
  for (size_t k = 0; k < windows; ++k) s << " ---: |";
  s << "\n";
  for (const auto& r : rows) {
    rowCells(r);
    for (size_t k = 0; k < windows; ++k)
      s << " " << (k < r.drift.size() && r.drift[k].n ? fixed2(r.drift[k].mean) : "-") << " |";
    s << "\n";
  }
  return s.str();
}

std::string studyCsv(const StudyConfig& config, const std::vector<StudyRow>& rows) {
  std::ostringstream s;
  for (const auto& f : config.factors) s << f.name << ",";
  s << "method,split,metric,mean,sd,n";
  for (int seed : config.seeds) s << ",seed" << seed;
  s << "\n";
  auto num = [](double x) {
    if (!std::isfinite(x)) return std::string();
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.10g", x);
    return std::string(buf);
  };
  auto line = [&](const StudyRow& r, const std::string& split, const std::string& metric, const SeedSpread& v) {
    for (const auto& l : r.levels) s << l << ",";
    s << '"' << r.method << "\"," << split << "," << metric << "," << (v.n ? num(v.mean) : "") << ","
      << (v.n ? num(v.sd) : "") << "," << v.n;
    for (double x : v.values) s << "," << num(x);
    s << "\n";
  };
  for (const auto& r : rows) {
    for (const auto& split : config.splits) {
      line(r, split, "l2v_cm", r.l2v.at(split));
      line(r, split, "jitter_ratio", r.jitter.at(split));
    }
    if (r.mocapL2v.n) {
      line(r, config.splits.back(), "mocap_l2v_cm", r.mocapL2v);
      line(r, config.splits.back(), "mocap_jitter_ratio", r.mocapJitter);
    }
    for (size_t k = 0; k < r.drift.size(); ++k) {
      line(r, config.splits.back(), "drift_window" + std::to_string(k) + "_l2v_cm", r.drift[k]);
    }
  }
  return s.str();
}

StudyResult runStudy(const StudyConfig& cfg, const std::string& origin, bool progress,
                     const std::string& trjExecutable, bool overwrite) {
  const auto t0 = std::chrono::steady_clock::now();
  const nlohmann::json base = readJsonFile(cfg.experiment);
  // The cells: the cross product of the factors' levels, the first factor slowest.
  std::vector<std::vector<size_t>> cells{{}};
  for (const auto& f : cfg.factors) {
    std::vector<std::vector<size_t>> next;
    for (const auto& c : cells)
      for (size_t i = 0; i < f.levels.size(); ++i) {
        next.push_back(c);
        next.back().push_back(i);
      }
    cells = next;
  }
  const fs::path out(cfg.out);
  StudyResult result;
  size_t done = 0;
  const size_t total = cells.size() * cfg.seeds.size();
  for (const auto& cell : cells) {
    std::vector<std::string> levelNames;
    for (size_t k = 0; k < cell.size(); ++k) levelNames.push_back(cfg.factors[k].levels[cell[k]].name);
    std::vector<std::map<std::string, std::vector<MethodResult>>> runs;
    for (int seed : cfg.seeds) {
      nlohmann::json j = base;
      j["preview"] = false;
      j["eval_splits"] = cfg.splits;
      for (size_t k = 0; k < cell.size(); ++k)
        for (const auto& o : cfg.factors[k].levels[cell[k]].experiment_set) applyOverride(j, o);
      for (size_t k = 0; k < cell.size(); ++k) {
        const StudyLevel& level = cfg.factors[k].levels[cell[k]];
        for (const auto& o : level.dataset_set) j["dataset_set"].push_back(o);
        for (const auto& o : level.train_set) j["train_set"].push_back(o);
      }
      j["train_set"].push_back("seed=" + std::to_string(seed));
      j["out"] = (out / cellFolder(levelNames) / ("seed" + std::to_string(seed))).string();
      const std::string where = origin + " (cell " + cellFolder(levelNames) + ", seed " + std::to_string(seed) + ")";
      ExperimentConfig e = parseConfig<ExperimentConfig>(j, where);
      spdlog::info("study: run {}/{}: {}", ++done, total, e.out);
      ExperimentResult r = runExperiment(e, where, progress, trjExecutable, overwrite);
      runs.push_back(r.bySplit);
    }
    std::vector<StudyRow> rows = summariseCell(levelNames, runs, cfg.splits);
    result.rows.insert(result.rows.end(), rows.begin(), rows.end());
  }

  fs::create_directories(out);
  result.markdown = studyMarkdown(cfg, result.rows);
  writeFileAtomic((out / "study.md").string(), result.markdown);
  writeFileAtomic((out / "study.csv").string(), studyCsv(cfg, result.rows));
  result.files = {(out / "study.md").string(), (out / "study.csv").string()};
  if (!cfg.plot_factor.empty()) {
    // One line per method and combination of the other factors' levels.
    const size_t pf = size_t(std::find_if(cfg.factors.begin(), cfg.factors.end(),
                                          [&](const StudyFactor& f) { return f.name == cfg.plot_factor; }) -
                             cfg.factors.begin());
    std::vector<PlotSeries> series;
    for (const auto& r : result.rows) {
      std::vector<std::string> others;
      for (size_t k = 0; k < r.levels.size(); ++k)
        if (k != pf) others.push_back(r.levels[k]);
      const std::string name = r.method + (others.empty() ? "" : " (" + joined(others, ", ") + ")");
      auto it = std::find_if(series.begin(), series.end(), [&](const PlotSeries& p) { return p.name == name; });
      if (it == series.end()) it = series.insert(series.end(), PlotSeries{name, {}, {}});
      const auto& level = *std::find_if(cfg.factors[pf].levels.begin(), cfg.factors[pf].levels.end(),
                                        [&](const StudyLevel& l) { return l.name == r.levels[pf]; });
      const SeedSpread& v = r.l2v.at(cfg.plot_split);
      it->x.push_back(level.x);
      it->y.push_back(v.n ? v.mean : std::numeric_limits<double>::quiet_NaN());
    }
    PlotOptions po;
    po.title = "L2-V on the " + cfg.plot_split + " bodies, mean over motions and seeds";
    po.xLabel = cfg.plot_factor;
    po.yLabel = "L2-V (cm)";
    po.yScale = AxisScale::linear;
    writeLinePlot((out / "study.png").string(), series, po);
    result.files.push_back((out / "study.png").string());
  }
  // The drift: one line per cell and method, L2-V by window on the last split.
  std::vector<PlotSeries> drift;
  int window = 0;
  for (const auto& r : result.rows) {
    if (r.drift.size() < 2) continue;
    PlotSeries p{r.method + (r.levels.empty() ? "" : " (" + joined(r.levels, ", ") + ")"), {}, {}};
    for (size_t k = 0; k < r.drift.size(); ++k) {
      p.x.push_back(double(k));
      p.y.push_back(r.drift[k].n ? r.drift[k].mean : std::numeric_limits<double>::quiet_NaN());
    }
    drift.push_back(p);
    window = r.driftWindow;
  }
  if (!drift.empty()) {
    PlotOptions po;
    po.title = "L2-V by window on the " + cfg.splits.back() + " bodies, mean over motions and seeds";
    po.height = 540 + 40 * int(std::min<size_t>(drift.size(), 12));  // room for a legend of many rows
    po.xLabel = "window (" + std::to_string(window) + " frames)";
    po.yLabel = "L2-V (cm)";
    po.yScale = AxisScale::linear;
    writeLinePlot((out / "drift.png").string(), drift, po);
    result.files.push_back((out / "drift.png").string());
  }
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

}  // namespace trj
