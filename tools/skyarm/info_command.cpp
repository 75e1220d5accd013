/// @file
/// `skyarm info FILE` and `skyarm export FILE --out DIR [--topics T...] [--allow-partial]`
/// (the MCAP engineer). The work is in tools/mcap (info.h, export.h); this is the CLI glue.
///
/// Exit codes: 0 ok; 2 the file cannot be opened, is not MCAP, or (export) a named topic is
/// not in it, or the export is partial (the file was cut short or corrupt, or payloads did not
/// decode: everything readable is still written, and the message says where reading stopped;
/// --allow-partial makes that a warning with exit 0, for files of a killed recorder);
/// 1 a CSV could not be written. `info` describes partial files with exit 0.

#include <iostream>
#include <string>
#include <vector>

#include "common/mcap/mcap.h"
#include "tools/mcap/info.h"
#include "tools/skyarm/commands.h"
#ifdef SKYARM_WITH_DDS
#include "tools/mcap/export.h"
#endif

namespace skyarm::tools {

void register_mcap_commands(CLI::App& app, int* exit_code) {
  auto file = std::make_shared<std::string>();
  CLI::App* info = app.add_subcommand("info", "Describe an MCAP recording: topics, types, counts, rates, "
                                              "duration, whether it was closed cleanly, where reading stopped");
  info->add_option("file", *file, "MCAP file")->required();
  info->callback([file, exit_code] {
    try {
      const auto report = skyarm::mcap::tools::inspect(*file);
      std::cout << skyarm::mcap::tools::format_info(report);
      *exit_code = 0;
    } catch (const skyarm::mcap::McapError& e) {
      std::cerr << "skyarm info: " << e.what() << "\n";
      *exit_code = 2;
    }
  });

#ifdef SKYARM_WITH_DDS
  struct ExportArgs {
    std::string file, out;
    std::vector<std::string> topics;
    bool allow_partial = false;
  };
  auto args = std::make_shared<ExportArgs>();
  CLI::App* ex = app.add_subcommand("export", "Write one CSV per topic of an MCAP recording, payloads decoded");
  ex->add_option("file", args->file, "MCAP file")->required();
  ex->add_option("--out", args->out, "output directory (created if missing)")->required();
  ex->add_option("--topics", args->topics, "only these topics (default: all)");
  ex->add_flag("--allow-partial", args->allow_partial,
               "exit 0 for a file that ends early or has undecodable messages (still reported)");
  ex->callback([args, exit_code] {
    namespace t = skyarm::mcap::tools;
    t::ExportResult r;
    try {
      r = t::export_csv(args->file, args->out, args->topics);
    } catch (const skyarm::mcap::McapError& e) {
      std::cerr << "skyarm export: " << e.what() << "\n";
      *exit_code = 2;
      return;
    } catch (const std::invalid_argument& e) {
      std::cerr << "skyarm export: " << e.what() << "\n";
      *exit_code = 2;
      return;
    }
    for (const auto& te : r.topics) {
      std::cout << te.file << ": " << te.rows << " rows (" << te.topic << ", " << te.type << ")\n";
      if (te.undecodable > 0) {
        std::cerr << "skyarm export: " << te.topic << ": " << te.undecodable << " messages do not decode as "
                  << te.type << " (first: " << te.first_undecodable << "); left out\n";
      }
    }
    for (const auto& s : r.skipped) std::cerr << "skyarm export: skipped " << s << "\n";
    if (!r.stopped.empty()) {
      std::cerr << "skyarm export: partial read of " << args->file << ": stopped at byte " << r.bytes_read << " of "
                << r.file_size << ": " << r.stopped << "\n";
    }
    *exit_code = (r.complete() || args->allow_partial) ? 0 : 2;
  });
#endif
}

}  // namespace skyarm::tools
