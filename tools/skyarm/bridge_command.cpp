/// @file
/// `skyarm bridge [ARGS...]`: runs the bridge component (components/bridge, the `bridge`
/// executable next to `skyarm`) with ARGS unchanged, so `skyarm bridge --help` is the
/// component's own help. docs/bridge.md.

#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "tools/skyarm/commands.h"

namespace skyarm::tools {

void register_bridge_commands(CLI::App& app, int* exit_code) {
  auto* cmd = app.add_subcommand("bridge",
                                 "live Foxglove WebSocket view of every topic (runs the bridge component; "
                                 "`skyarm bridge --help` lists its options)");
  cmd->prefix_command();
  cmd->set_help_flag();  // --help goes to the component
  cmd->callback([cmd, exit_code]() {
    std::error_code ec;
    const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", ec);
    const std::string exe = (ec ? std::filesystem::path("bridge") : self.parent_path() / "bridge").string();
    std::vector<std::string> args{exe};
    for (const auto& a : cmd->remaining()) args.push_back(a);
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    std::cout.flush();
    ::execv(exe.c_str(), argv.data());
    std::cerr << "skyarm bridge: cannot run " << exe << ": " << std::strerror(errno) << "\n";
    *exit_code = 1;
  });
}

}  // namespace skyarm::tools
