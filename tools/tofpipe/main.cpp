// `tofpipe`: the command line of the pipeline. Subcommands: launch, topic list|hz|echo,
// node list, doctor, moments, sim render|scenes. Exit codes are the same for all
// (tofpipe/runtime/exit_code.hpp): 0 ok, 1 runtime failure, 2 usage/config error, 3 dependency
// unavailable, 4 a node failed.
#include <cstdio>
#include <exception>

#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include "cli_common.hpp"
#include "tofpipe/runtime/exit_code.hpp"
#ifdef TOFPIPE_CLI_HAS_MOMENTS
#include "moments_command.hpp"
#endif
#ifdef TOFPIPE_CLI_HAS_SIM
#include "sim_command.hpp"
#endif
#ifdef TOFPIPE_CLI_HAS_EVALUATE
#include "evaluate_command.hpp"
#endif
#ifdef TOFPIPE_CLI_HAS_CALIBRATE
#include "calibrate_command.hpp"
#endif
#ifdef TOFPIPE_CLI_HAS_BENCH
#include "bench_command.hpp"
#endif

int main(int argc, char** argv) {
  CLI::App app{
      "tofpipe: real-time AMCW time-of-flight pipeline.\n"
      "Exit codes (all subcommands): 0 ok, 1 runtime failure, 2 usage or configuration error,\n"
      "3 dependency unavailable (iox-roudi / RouDi), 4 a launched node failed.",
      "tofpipe"};
  app.require_subcommand(1);
  app.fallthrough(false);
  tofpipe::cli::add_launch_command(app);
  tofpipe::cli::add_topic_command(app);
  tofpipe::cli::add_node_command(app);
  tofpipe::cli::add_doctor_command(app);
#ifdef TOFPIPE_CLI_HAS_MOMENTS
  tofpipe::cli::add_moments_command(app);
#endif
#ifdef TOFPIPE_CLI_HAS_SIM
  tofpipe::cli::add_sim_command(app);
#endif
#ifdef TOFPIPE_CLI_HAS_EVALUATE
  tofpipe::cli::add_evaluate_command(app);
#endif
#ifdef TOFPIPE_CLI_HAS_CALIBRATE
  tofpipe::cli::add_calibrate_command(app);
#endif
#ifdef TOFPIPE_CLI_HAS_BENCH
  tofpipe::cli::add_bench_command(app);
#endif
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);  // prints the help of the (sub)command asked; 0
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::RuntimeError& e) {
    return e.get_exit_code();  // a subcommand's own result (exit_with)
  } catch (const CLI::ParseError& e) {
    app.exit(e);  // prints the usage error
    return tofpipe::runtime::kExitUsageError;
  } catch (const std::exception& e) {
    fmt::print(stderr, "tofpipe: error: {}\n", e.what());
    return tofpipe::runtime::kExitRuntimeFailure;
  }
  return tofpipe::runtime::kExitOk;
}
