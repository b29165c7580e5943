#include "tofpipe/bench/writers.hpp"

#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <thread>

#ifndef TOFPIPE_BUILD_TYPE
#define TOFPIPE_BUILD_TYPE "unknown"
#endif

namespace tofpipe::bench {
namespace fs = std::filesystem;
namespace {

// Numbers: 9 significant digits, never NaN/inf (written as empty: not applicable).
std::string num(double x) {
  if (!std::isfinite(x)) return "";
  char text[40];
  std::snprintf(text, sizeof text, "%.9g", x);
  return text;
}
std::string num(const std::optional<double>& x) {
  return x ? num(*x) : std::string();
}
std::string json_num(double x) {
  return std::isfinite(x) ? num(x) : std::string("null");
}

std::string run_command(const std::string& command) {
  std::string out;
  if (FILE* pipe = ::popen(command.c_str(), "r")) {
    char buffer[256];
    while (std::fgets(buffer, sizeof buffer, pipe)) out += buffer;
    ::pclose(pipe);
  }
  while (!out.empty() && (out.back() == '\n' || out.back() == '\r')) out.pop_back();
  return out;
}

const char* kResultColumns[] = {"scene",
                                "kind",
                                "method",
                                "m",
                                "base_frequency_hz",
                                "snr_level",
                                "snr_measured",
                                "takes",
                                "width",
                                "height",
                                "pixels",
                                "valid_fraction",
                                "all_mae_m",
                                "all_median_m",
                                "all_rmse_m",
                                "all_within_1cm",
                                "all_within_2cm",
                                "all_within_5cm",
                                "all_outlier_10cm",
                                "mp_pixels",
                                "mp_mae_m",
                                "mp_median_m",
                                "mp_rmse_m",
                                "mp_within_1cm",
                                "mp_within_2cm",
                                "mp_within_5cm",
                                "mp_outlier_10cm",
                                "cdf_error",
                                "crlb_range_m",
                                "ns_per_pixel_1t",
                                "pixels_per_s_1t",
                                "ns_per_pixel_all",
                                "pixels_per_s_all",
                                "threads_all",
                                "choice_single",
                                "choice_sparse",
                                "choice_diffuse",
                                "choice_flagged"};
constexpr std::size_t kResultCount = std::size(kResultColumns);

// The row's fields in column order; `quoted` marks the text fields (JSON strings).
std::array<std::string, kResultCount> result_fields(const ResultRow& r,
                                                    std::array<bool, kResultCount>& text) {
  text.fill(false);
  text[0] = text[1] = text[2] = true;
  const bool mp = r.mp_pixels > 0 && r.multipath.pixels > 0;
  auto stat = [&](double v) { return mp ? num(v) : std::string(); };
  // No valid pixel: the error statistics are not applicable (empty), not a perfect 0.
  const bool any_valid = r.all.pixels > 0;
  auto all_stat = [&](double v) { return any_valid ? num(v) : std::string(); };
  std::array<std::string, kResultCount> f = {r.scene,
                                             r.kind,
                                             r.method,
                                             std::to_string(r.m),
                                             num(r.base_frequency_hz),
                                             r.snr_level ? num(*r.snr_level) : std::string("scene"),
                                             num(r.snr_measured),
                                             std::to_string(r.takes),
                                             std::to_string(r.width),
                                             std::to_string(r.height),
                                             std::to_string(r.pixels),
                                             num(r.valid_fraction),
                                             all_stat(r.all.mae_m),
                                             all_stat(r.all.median_m),
                                             all_stat(r.all.rmse_m),
                                             all_stat(r.all.within_1cm),
                                             all_stat(r.all.within_2cm),
                                             all_stat(r.all.within_5cm),
                                             all_stat(r.all.outlier_10cm),
                                             std::to_string(r.mp_pixels),
                                             stat(r.multipath.mae_m),
                                             stat(r.multipath.median_m),
                                             stat(r.multipath.rmse_m),
                                             stat(r.multipath.within_1cm),
                                             stat(r.multipath.within_2cm),
                                             stat(r.multipath.within_5cm),
                                             stat(r.multipath.outlier_10cm),
                                             num(r.cdf_error),
                                             num(r.crlb_range_m),
                                             num(r.ns_per_pixel_1t),
                                             num(r.pixels_per_s_1t),
                                             num(r.ns_per_pixel_all),
                                             num(r.pixels_per_s_all),
                                             std::to_string(r.threads_all),
                                             r.choice ? num((*r.choice)[0]) : "",
                                             r.choice ? num((*r.choice)[1]) : "",
                                             r.choice ? num((*r.choice)[2]) : "",
                                             r.choice ? num((*r.choice)[3]) : ""};
  if (!r.snr_level) text[5] = true;
  return f;
}

const char* kStabilityColumns[] = {"map",
                                   "method",
                                   "m",
                                   "base_frequency_hz",
                                   "separation_m",
                                   "snr",
                                   "relative_strength",
                                   "trials",
                                   "success_rate",
                                   "success_rate_both"};

std::array<std::string, 10> stability_fields(const StabilityRow& s) {
  return {s.map,
          s.method,
          std::to_string(s.m),
          num(s.base_frequency_hz),
          num(s.separation_m),
          num(s.snr),
          num(s.relative_strength),
          std::to_string(s.trials),
          num(s.success_rate),
          num(s.success_rate_both)};
}

std::string json_string(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    if (static_cast<unsigned char>(c) < 0x20) continue;
    out += c;
  }
  return out + "\"";
}

void write_file(const fs::path& path, const std::string& bytes) {
  std::ofstream file(path, std::ios::binary);
  file.write(bytes.data(), std::streamsize(bytes.size()));
  if (!file) throw std::runtime_error("bench: cannot write " + path.string());
}

}  // namespace

RunMeta collect_meta(const Suite& suite, const std::string& source_dir) {
  RunMeta meta;
  meta.suite = suite.name;
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  char date[32];
  std::strftime(date, sizeof date, "%Y-%m-%dT%H:%M:%SZ", &utc);
  meta.date_utc = date;
  meta.git_commit = run_command("git -C '" + source_dir + "' rev-parse HEAD 2>/dev/null");
  if (meta.git_commit.empty()) meta.git_commit = "unknown";
  char host[256] = {};
  ::gethostname(host, sizeof host - 1);
  meta.host = host;
  std::ifstream cpuinfo("/proc/cpuinfo");
  for (std::string line; std::getline(cpuinfo, line);)
    if (line.rfind("model name", 0) == 0) {
      const auto colon = line.find(':');
      meta.cpu_model = colon == std::string::npos ? line : line.substr(colon + 2);
      break;
    }
  meta.cores = std::thread::hardware_concurrency();
  meta.build_type = TOFPIPE_BUILD_TYPE;
  return meta;
}

std::string results_csv(const SuiteResult& result) {
  std::string out;
  for (std::size_t i = 0; i < kResultCount; ++i)
    out += std::string(i ? "," : "") + kResultColumns[i];
  out += '\n';
  for (const auto& r : result.rows) {
    std::array<bool, kResultCount> text{};
    const auto f = result_fields(r, text);
    for (std::size_t i = 0; i < kResultCount; ++i) out += (i ? "," : "") + f[i];
    out += '\n';
  }
  return out;
}

std::string errors_csv(const SuiteResult& result) {
  std::string out = "scene,method,m,base_frequency_hz,snr_level,subset,quantile,error_m\n";
  for (const auto& r : result.rows) {
    const std::string head = r.scene + "," + r.method + "," + std::to_string(r.m) + "," +
                             num(r.base_frequency_hz) + "," +
                             (r.snr_level ? num(*r.snr_level) : std::string("scene")) + ",";
    for (const auto* subset : {&r.quantiles_all, &r.quantiles_multipath}) {
      const char* name = subset == &r.quantiles_all ? "all" : "multipath";
      for (std::size_t i = 0; i < subset->size(); ++i) {
        char q[16];
        std::snprintf(q, sizeof q, "%.2f", double(i) / double(subset->size() - 1));
        out += head + name + "," + q + "," + num((*subset)[i]) + "\n";
      }
    }
  }
  return out;
}

std::string stability_csv(const SuiteResult& result) {
  std::string out;
  for (std::size_t i = 0; i < std::size(kStabilityColumns); ++i)
    out += std::string(i ? "," : "") + kStabilityColumns[i];
  out += '\n';
  for (const auto& s : result.stability) {
    const auto f = stability_fields(s);
    for (std::size_t i = 0; i < f.size(); ++i) out += (i ? "," : "") + f[i];
    out += '\n';
  }
  return out;
}

std::string results_json(const SuiteResult& result, const RunMeta& meta) {
  std::string out = "{\"meta\": {";
  out += "\"suite\": " + json_string(meta.suite) + ", \"date\": " + json_string(meta.date_utc) +
         ", \"git_commit\": " + json_string(meta.git_commit) +
         ", \"host\": " + json_string(meta.host) +
         ", \"cpu_model\": " + json_string(meta.cpu_model) +
         ", \"cores\": " + std::to_string(meta.cores) +
         ", \"threads_all\": " + std::to_string(result.threads_all) +
         ", \"build_type\": " + json_string(meta.build_type) +
         ", \"wall_s\": " + json_num(result.wall_s) + ", \"cpu_s\": " + json_num(result.cpu_s) +
         "},\n\"results\": [";
  for (std::size_t k = 0; k < result.rows.size(); ++k) {
    std::array<bool, kResultCount> text{};
    const auto f = result_fields(result.rows[k], text);
    out += k ? ",\n  {" : "\n  {";
    for (std::size_t i = 0; i < kResultCount; ++i) {
      out += std::string(i ? ", " : "") + "\"" + kResultColumns[i] + "\": ";
      out += text[i] ? json_string(f[i]) : (f[i].empty() ? std::string("null") : f[i]);
    }
    out += "}";
  }
  out += "],\n\"stability\": [";
  for (std::size_t k = 0; k < result.stability.size(); ++k) {
    const auto f = stability_fields(result.stability[k]);
    out += k ? ",\n  {" : "\n  {";
    for (std::size_t i = 0; i < f.size(); ++i) {
      out += std::string(i ? ", " : "") + "\"" + kStabilityColumns[i] + "\": ";
      out += i < 2 ? json_string(f[i]) : (f[i].empty() ? std::string("null") : f[i]);
    }
    out += "}";
  }
  return out + "]}\n";
}

std::string npy(const PixelMap& map) {
  const bool u8 = !map.choice.empty();
  std::string header = std::string("{'descr': '") + (u8 ? "|u1" : "<f4") +
                       "', 'fortran_order': False, 'shape': (" + std::to_string(map.height) + ", " +
                       std::to_string(map.width) + "), }";
  // Magic (6) + version (2) + header length (2) + header + padding + '\n' ≡ 0 mod 64 (v1.0).
  const std::size_t unpadded = 10 + header.size() + 1;
  header.append((64 - unpadded % 64) % 64, ' ');
  header += '\n';
  std::string out = "\x93NUMPY";
  out += char(1);
  out += char(0);
  out += char(header.size() & 0xff);
  out += char((header.size() >> 8) & 0xff);
  out += header;
  if (u8)
    out.append(reinterpret_cast<const char*>(map.choice.data()), map.choice.size());
  else
    out.append(reinterpret_cast<const char*>(map.error.data()), map.error.size() * sizeof(float));
  return out;
}

void write_outputs(const std::string& dir, const SuiteResult& result, const RunMeta& meta) {
  std::error_code ec;
  fs::create_directories(fs::path(dir) / "maps", ec);
  if (ec) throw std::runtime_error("bench: cannot create " + dir + "/maps: " + ec.message());
  write_file(fs::path(dir) / "results.csv", results_csv(result));
  write_file(fs::path(dir) / "errors.csv", errors_csv(result));
  write_file(fs::path(dir) / "stability.csv", stability_csv(result));
  write_file(fs::path(dir) / "results.json", results_json(result, meta));
  for (const auto& map : result.maps) write_file(fs::path(dir) / "maps" / map.file, npy(map));
}

}  // namespace tofpipe::bench
