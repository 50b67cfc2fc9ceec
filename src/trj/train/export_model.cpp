#include "trj/train/export_model.hpp"

#include <filesystem>

#include "trj/core/error.hpp"
#include "trj/train/checkpoint.hpp"

namespace fs = std::filesystem;

namespace trj {

ExportedModel exportModel(const std::string& in, const std::string& out, bool overwrite) {
  std::error_code ec;
  if (!overwrite && fs::exists(out, ec)) throw OutputExists(out, "exists (pass --overwrite to replace it)");
  LoadedCheckpoint ck = loadCheckpoint(in);
  nlohmann::json meta = ck.meta;
  meta["exported_from"] = in;
  saveCheckpoint(out, ck.model, nullptr, meta, {});
  ExportedModel r;
  r.path = out;
  for (const auto& p : ck.model->parameters()) r.parameters += p.numel();
  r.bytes = int64_t(fs::file_size(out, ec));
  return r;
}

}  // namespace trj
