// autodig: simulator, training environment and deployment tools for continuous autonomous
// excavation with a scaled hydraulic excavator. `autodig --help` lists the subcommands.
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "cli.h"

int main(int argc, char** argv) {
  using autodig::apps::Registry;
  std::vector<std::string> args(argv + 1, argv + argc);
  auto usage = [] {
    std::printf(
        "usage: autodig <command> [options]   (autodig <command> --help for details)\n\n"
        "commands:\n");
    for (const auto& c : Registry()) std::printf("  %-18s %s\n", c.name.c_str(), c.summary.c_str());
  };
  if (args.empty() || args[0] == "--help" || args[0] == "-h" || args[0] == "help") {
    usage();
    return args.empty() ? 2 : 0;
  }
  // Longest match of "word" or "word word" against the registry.
  for (int words = 2; words >= 1; --words) {
    if (int(args.size()) < words) continue;
    std::string name = args[0];
    if (words == 2) name += " " + args[1];
    for (const auto& c : Registry()) {
      if (c.name != name) continue;
      try {
        return c.run(std::vector<std::string>(args.begin() + words, args.end()));
      } catch (const std::exception& e) {
        std::fprintf(stderr, "autodig %s: error: %s\n", name.c_str(), e.what());
        return 1;
      }
    }
  }
  // A group name alone ("autodig eval") lists its members.
  bool group = false;
  for (const auto& c : Registry())
    if (c.name.rfind(args[0] + " ", 0) == 0) {
      if (!group) std::printf("autodig %s: choose one of:\n", args[0].c_str());
      group = true;
      std::printf("  %-18s %s\n", c.name.c_str(), c.summary.c_str());
    }
  if (group) return 2;
  std::fprintf(stderr, "autodig: unknown command '%s'\n\n", args[0].c_str());
  usage();
  return 2;
}
