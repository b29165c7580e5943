// `tofpipe moments`: run the moment-problem math of tofpipe::core on moment vectors from a file
// or stdin, one pixel per line, and print one JSON line per pixel (docs/core-baselines-doppler.md).
//
// Input (one pixel per line; `#` comments and empty lines are skipped; format auto-detected per
// line: a line starting with `{` is JSON, anything else CSV):
//   JSON lines  {"m":3,"f":23e6,"b":[[re0,im0],[re1,im1],[re2,im2],[re3,im3]]}   (+ optional "id")
//   CSV         m,f,re0,im0,re1,im1,...,re_m,im_m          (a header line "m,f,..." is skipped)
// m: number of harmonics (integer 1..8); f: base frequency [Hz] > 0; b_j = ∫h e^{+ijφ}dφ in any
// consistent unit; b_0 must be real (im0 = 0).
//
// Output per good line (JSON, one line):
//   {"line":N,["id":...,]"m":3,"f":2.3e7,"valid":true,"positive_definite":true,"lambda_min":…,
//    "pisarenko":{"status":"ok","uniform":λ,"returns":[{"phase":…,"range":…,"weight":…},…]},
//    "mese":{"status":"ok","range":…,"biased":false},"status":"ok"[,"density":{"phase_step":…,
//    "values":[…]}]}
// Bad line: "moments: <file>:<line>: field '<name>': <problem> (value '<text>')" on stderr; the
// other lines are still processed; the command then fails with exit code 1.
#pragma once

#include <iosfwd>
#include <string>

namespace CLI {
class App;
}

namespace tofpipe::cli {

struct MomentsOptions {
  std::string input = "-";          ///< file path, or "-" for stdin
  std::string format = "auto";      ///< auto | json | csv
  int density_samples = 0;          ///< > 0: also print N MESE density samples at φ_n = 2πn/N
  double relative_threshold = 0.1;  ///< first return / peak above this × the strongest
  double relative_bias = 4e-3;      ///< ε / b₀ for MESE biasing (Sec. 4.3, 6)
  bool bias = true;                 ///< bias before MESE (Sec. 6)
};

/// Registers the `moments` subcommand on the `tofpipe` app. Its callback reads options.input and
/// throws CLI::RuntimeError(1) after processing everything if any line was bad (main turns it
/// into the exit code with app.exit(e)); a file that cannot be opened is CLI::RuntimeError(2).
void add_moments_command(CLI::App& root);

/// The command body. Reads `in` (called `source` in messages), writes JSON lines to `out` and
/// one message per bad line to `err`. Returns the number of bad lines.
int run_moments(const MomentsOptions& options, std::istream& in, const std::string& source,
                std::ostream& out, std::ostream& err);

}  // namespace tofpipe::cli
