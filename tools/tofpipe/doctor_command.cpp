// `tofpipe doctor`: checks what the pipeline needs on this host and says how to fix what is
// missing: iox-roudi on PATH, the RouDi config, whether RouDi runs, /dev/shm large enough for the
// config's mempools, the node executables, and USB devices (cameras).
#include <sys/statvfs.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "cli_common.hpp"
#include "tofpipe/launcher/node_lookup.hpp"
#include "tofpipe/transport/roudi.hpp"
#include "tofpipe/transport/roudi_config.hpp"

namespace tofpipe::cli {
namespace {
namespace fs = std::filesystem;

struct DoctorOptions {
  std::string roudi_config;
  std::string usb_root = "/sys/bus/usb/devices";
};

struct Report {
  int failures = 0;
  int warnings = 0;
  void ok(const std::string& text) { fmt::print("[ ok ] {}\n", text); }
  void info(const std::string& text) { fmt::print("[info] {}\n", text); }
  void warn(const std::string& text) {
    ++warnings;
    fmt::print("[warn] {}\n", text);
  }
  void fail(const std::string& text) {
    ++failures;
    fmt::print("[FAIL] {}\n", text);
  }
};

std::string find_on_path(const std::string& program) {
  const char* path = std::getenv("PATH");
  if (path == nullptr) return {};
  std::string_view rest = path;
  while (true) {
    const auto colon = rest.find(':');
    const fs::path candidate = fs::path(std::string(rest.substr(0, colon))) / program;
    if (::access(candidate.c_str(), X_OK) == 0) return candidate.string();
    if (colon == std::string_view::npos) return {};
    rest.remove_prefix(colon + 1);
  }
}

std::string read_line(const fs::path& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  return line;
}

void check_usb(Report& report, const std::string& root) {
  std::error_code ec;
  if (!fs::is_directory(root, ec)) {
    report.info(
        fmt::format("no USB bus ({} does not exist): no camera can be attached here; "
                    "the sim node replays synthetic scenes instead",
                    root));
    return;
  }
  int devices = 0;
  int texas_instruments = 0;
  for (fs::directory_iterator it(root, ec), end; !ec && it != end; it.increment(ec)) {
    const fs::path vendor_file = it->path() / "idVendor";
    if (!fs::exists(vendor_file, ec)) continue;  // interfaces, not devices
    const std::string vendor = read_line(vendor_file);
    const std::string product_id = read_line(it->path() / "idProduct");
    std::string product = read_line(it->path() / "product");
    const std::string manufacturer = read_line(it->path() / "manufacturer");
    ++devices;
    // The OPT8241 (seed 002's sensor) is a Texas Instruments device: USB vendor id 0451.
    const bool ti = vendor == "0451";
    if (ti) ++texas_instruments;
    report.info(fmt::format(
        "USB {} {}:{} {} {}{}", it->path().filename().string(), vendor, product_id, manufacturer,
        product, ti ? "  <- Texas Instruments (OPT8241 ToF sensors are TI devices)" : ""));
  }
  if (devices == 0) {
    report.info(
        fmt::format("no USB devices under {}: no camera attached; the sim node replays "
                    "synthetic scenes instead",
                    root));
  } else if (texas_instruments == 0) {
    report.info(
        fmt::format("{} USB device(s), none from Texas Instruments (no OPT8241 camera)", devices));
  }
}

void run_doctor(const DoctorOptions& options) {
  Report report;
  // 1. The daemon binary.
  const std::string roudi_binary = find_on_path("iox-roudi");
  if (roudi_binary.empty()) {
    report.fail(
        "iox-roudi is not on PATH: install Debian package 'iceoryx' (scripts/install-deps)");
  } else {
    report.ok(fmt::format("iox-roudi found: {}", roudi_binary));
  }
  // 2. The RouDi config and its shared-memory budget.
  const std::string config_path =
      options.roudi_config.empty() ? transport::default_roudi_config_path() : options.roudi_config;
  std::uint64_t needed_bytes = 0;
  auto config = transport::load_roudi_config(config_path);
  if (!config) {
    report.fail(fmt::format("RouDi config: {}", config.error().message()));
  } else {
    needed_bytes = config->total_bytes();
    report.ok(fmt::format("RouDi config {}: {} mempools, largest chunk {}, total {}", config_path,
                          config->mempools.size(), format_bytes(config->largest_chunk_size()),
                          format_bytes(needed_bytes)));
  }
  // 3. The daemon itself.
  const bool running = transport::roudi_running();
  if (running) {
    report.ok(fmt::format("RouDi is running (socket {})", transport::kRoudiSocketPath));
  } else {
    report.warn(
        fmt::format("RouDi is not running (no answer on {}); `tofpipe launch` starts one, "
                    "or run `iox-roudi -c {}`",
                    transport::kRoudiSocketPath, config_path));
  }
  // 4. /dev/shm against the pools.
  struct statvfs shm {};
  if (::statvfs("/dev/shm", &shm) != 0) {
    report.fail("/dev/shm is not mounted: iceoryx needs it (mount -t tmpfs tmpfs /dev/shm)");
  } else {
    const std::uint64_t size = static_cast<std::uint64_t>(shm.f_blocks) * shm.f_frsize;
    const std::uint64_t free = static_cast<std::uint64_t>(shm.f_bavail) * shm.f_frsize;
    const std::string line =
        fmt::format("/dev/shm size {}, free {}, RouDi pools need {}", format_bytes(size),
                    format_bytes(free), format_bytes(needed_bytes));
    if (needed_bytes > size) {
      report.fail(line + ": too small (enlarge it, e.g. docker --shm-size, or shrink the pools)");
    } else if (!running && needed_bytes > free) {
      report.fail(line + ": not enough free space for RouDi to start");
    } else {
      report.ok(line);
    }
  }
  // 5. Node executables.
  const auto types = launcher::available_node_types();
  const auto search = launcher::node_search_path();
  if (types.empty()) {
    report.warn(
        fmt::format("no node executables (tofpipe_node_*) in {}: build them "
                    "(ninja tofpipe_nodes)",
                    fmt::join(search, ":")));
  } else {
    report.ok(fmt::format("{} node types: {} (searched {})", types.size(), fmt::join(types, ", "),
                          fmt::join(search, ":")));
  }
  // 6. Cameras.
  check_usb(report, options.usb_root);

  fmt::print("{} failure(s), {} warning(s)\n", report.failures, report.warnings);
  exit_with(report.failures == 0 ? runtime::kExitOk : runtime::kExitUnavailable);
}

}  // namespace

void add_doctor_command(CLI::App& root) {
  auto options = std::make_shared<DoctorOptions>();
  CLI::App* cmd = root.add_subcommand(
      "doctor",
      "Check this host: iox-roudi, the RouDi config, RouDi running, /dev/shm size, node "
      "executables, USB cameras. Exit: 0 no failures (warnings allowed), 3 something required "
      "is missing.");
  cmd->add_option("--roudi-config", options->roudi_config,
                  "RouDi config to check (default: $TOFPIPE_ROUDI_CONFIG or config/roudi.toml)");
  cmd->add_option("--usb-root", options->usb_root, "where USB devices are listed")
      ->capture_default_str();
  cmd->callback([options] { run_doctor(*options); });
}

}  // namespace tofpipe::cli
