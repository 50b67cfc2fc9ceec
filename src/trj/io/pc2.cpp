#include "trj/io/pc2.hpp"

#include <unistd.h>

#include <cerrno>

#include <filesystem>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

#include "trj/core/atomic_file.hpp"
#include "trj/core/error.hpp"
#include "trj/io/little_endian.hpp"

namespace trj {

namespace {
constexpr char kSignature[12] = {'P', 'O', 'I', 'N', 'T', 'C', 'A', 'C', 'H', 'E', '2', '\0'};
constexpr size_t kHeaderBytes = 32;

using namespace little_endian;

float toF32(double v, const char* what) {
  if (!std::isfinite(v) || std::fabs(v) > double(std::numeric_limits<float>::max()))
    throw RuntimeFailure(std::string("PC2: ") + what + " is not a finite float32 value");
  return float(v);
}
}  // namespace

PointCache parsePc2(const std::string& bytes, const std::string& where) {
  if (bytes.size() < kHeaderBytes)
    throw InputError(where, "not a PC2 file: " + std::to_string(bytes.size()) +
                                " bytes, shorter than the 32-byte header");
  const auto* p = reinterpret_cast<const unsigned char*>(bytes.data());
  if (std::memcmp(p, kSignature, 12) != 0)
    throw InputError(where, "not a PC2 file: missing the \"POINTCACHE2\" signature");
  int32_t version = loadI32(p + 12), points = loadI32(p + 16), samples = loadI32(p + 28);
  float start = loadF32(p + 20), rate = loadF32(p + 24);
  if (version != 1)
    throw InputError(where, "PC2 version " + std::to_string(version) + " is not supported (expected 1)");
  if (points < 0 || samples < 0)
    throw InputError(where, "negative count in header (numPoints " + std::to_string(points) +
                                ", numSamples " + std::to_string(samples) + ")");
  if (points == 0 && samples > 0)
    throw InputError(where, "header declares " + std::to_string(samples) + " samples of 0 points");
  if (!std::isfinite(start) || !std::isfinite(rate))
    throw InputError(where, "startFrame or sampleRate is not finite");
  uint64_t expected = kHeaderBytes + uint64_t(12) * uint64_t(points) * uint64_t(samples);
  if (uint64_t(bytes.size()) != expected)
    throw InputError(where, "size is " + std::to_string(bytes.size()) + " bytes but the header (" +
                                std::to_string(points) + " points, " + std::to_string(samples) +
                                " samples) needs " + std::to_string(expected));
  PointCache cache;
  cache.startFrame = start;
  cache.sampleRate = rate;
  cache.frames.resize(size_t(samples));
  const unsigned char* q = p + kHeaderBytes;
  for (int32_t s = 0; s < samples; ++s) {
    Vertices& V = cache.frames[size_t(s)];
    V.resize(points, 3);
    for (int32_t i = 0; i < points; ++i)
      for (int c = 0; c < 3; ++c, q += 4) {
        float v = loadF32(q);
        if (!std::isfinite(v))
          throw InputError(where, "sample " + std::to_string(s) + ", point " + std::to_string(i) +
                                      ": coordinate is not finite");
        V(i, c) = v;
      }
  }
  return cache;
}

PointCache readPc2(const std::string& path) { return parsePc2(readFile(path), path); }

std::string serializePc2(const PointCache& cache) {
  const int64_t points = cache.frames.empty() ? 0 : cache.frames.front().rows();
  const int64_t samples = int64_t(cache.frames.size());
  if (points > std::numeric_limits<int32_t>::max() || samples > std::numeric_limits<int32_t>::max())
    throw InputError("PC2", "too many points or samples for the format");
  for (size_t s = 0; s < cache.frames.size(); ++s)
    if (cache.frames[s].rows() != points)
      throw InputError("PC2", "sample " + std::to_string(s) + " has " +
                                  std::to_string(cache.frames[s].rows()) + " points, sample 0 has " +
                                  std::to_string(points));
  std::string out;
  out.reserve(size_t(kHeaderBytes + 12 * points * samples));
  out.append(kSignature, 12);
  appendI32(out, 1);
  appendI32(out, int32_t(points));
  appendF32(out, toF32(cache.startFrame, "startFrame"));
  appendF32(out, toF32(cache.sampleRate, "sampleRate"));
  appendI32(out, int32_t(samples));
  for (size_t s = 0; s < cache.frames.size(); ++s) {
    const Vertices& V = cache.frames[s];
    for (int64_t i = 0; i < points; ++i)
      for (int c = 0; c < 3; ++c) {
        double v = V(i, c);
        if (!std::isfinite(v) || std::fabs(v) > double(std::numeric_limits<float>::max()))
          throw RuntimeFailure("PC2: sample " + std::to_string(s) + ", point " +
                               std::to_string(i) + ": coordinate is not a finite float32 value");
        appendF32(out, float(v));
      }
  }
  return out;
}

void writePc2(const std::string& path, const PointCache& cache) {
  std::string bytes;
  try {
    bytes = serializePc2(cache);
  } catch (const InputError& e) {
    throw InputError(path + ": " + e.what());
  } catch (const RuntimeFailure& e) {
    throw RuntimeFailure(path + ": " + e.what());
  }
  writeFileAtomic(path, bytes);
}

Pc2StreamWriter::Pc2StreamWriter(std::string path, int points, int frames, double startFrame, double sampleRate)
    : path_(std::move(path)), points_(points), frames_(frames) {
  std::error_code ec;
  auto parent = std::filesystem::path(path_).parent_path();
  if (!parent.empty()) std::filesystem::create_directories(parent, ec);
  tmp_ = temporaryPathFor(path_);
  file_ = std::fopen(tmp_.c_str(), "wb");
  if (!file_) throw RuntimeFailure(path_ + ": cannot write: " + std::strerror(errno));
  char header[32] = {};
  std::memcpy(header, "POINTCACHE2", 11);
  int32_t version = 1, np = points, ns = frames;
  float start = float(startFrame), rate = float(sampleRate);
  std::memcpy(header + 12, &version, 4);
  std::memcpy(header + 16, &np, 4);
  std::memcpy(header + 20, &start, 4);
  std::memcpy(header + 24, &rate, 4);
  std::memcpy(header + 28, &ns, 4);
  if (std::fwrite(header, 1, 32, file_) != 32) throw RuntimeFailure(path_ + ": write failed");
}

Pc2StreamWriter::~Pc2StreamWriter() {
  if (file_) {
    std::fclose(file_);
    std::remove(tmp_.c_str());
  }
}

void Pc2StreamWriter::addFrame(const Vertices& frame) {
  TRJ_ASSERT(frame.rows() == points_, "PC2 frame has the wrong vertex count");
  TRJ_ASSERT(written_ < frames_, "more PC2 frames than announced");
  std::vector<float> buf(static_cast<size_t>(points_) * 3);
  for (int i = 0; i < points_ * 3; ++i) {
    double v = frame.data()[i];
    if (!std::isfinite(v) || std::abs(v) > 3.0e38)
      throw RuntimeFailure(path_ + ": frame " + std::to_string(written_) + " has a non-finite vertex; nothing written");
    buf[size_t(i)] = float(v);
  }
  if (std::fwrite(buf.data(), sizeof(float), buf.size(), file_) != buf.size())
    throw RuntimeFailure(path_ + ": write failed (disk full?)");
  ++written_;
}

std::string Pc2StreamWriter::finish() {
  TRJ_ASSERT(written_ == frames_, "PC2 stream finished with missing frames");
  bool ok = std::fflush(file_) == 0;
  ok = std::fclose(file_) == 0 && ok;
  file_ = nullptr;
  std::error_code ec;
  if (ok) std::filesystem::rename(tmp_, path_, ec);
  if (!ok || ec) {
    std::remove(tmp_.c_str());
    throw RuntimeFailure(path_ + ": cannot write point cache");
  }
  return path_;
}

}  // namespace trj
