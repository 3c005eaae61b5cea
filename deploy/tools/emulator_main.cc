// autodig-emulator: the STM32 side of the link on a pseudo-terminal, so that autodig-deploy (or
// any tool) can be run against it exactly as against /dev/ttyTHS1.
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <exception>
#include <string>
#include <vector>

#include "autodig/core/files.h"
#include "autodig/deploy/serial_port.h"
#include "autodig/deploy/stm32_emulator.h"
#include "autodig/hydraulics/machine_params.h"

namespace {

constexpr const char* kUsage =
    "usage: autodig-emulator [--machine FILE.yaml] [--link PATH] [--help]\n"
    "\n"
    "Emulates the excavator's STM32 controller (STM32-LINK.md) on a pseudo-terminal: 20 Hz\n"
    "telemetry, 10 Hz sensors, the mode state machine, the velocity loop, the 300-ms command\n"
    "watchdog, over the actuator model of the given machine. Prints the pty's path, then runs\n"
    "until SIGINT or SIGTERM.\n"
    "\n"
    "  --machine FILE  machine parameters (default: assets/machines/real.yaml)\n"
    "  --link PATH     also make PATH a symlink to the pty (removed on exit; an existing\n"
    "                  symlink there is replaced, any other file is an error)\n"
    "  --help          this text\n";

int Usage(const std::string& why) {
  std::fprintf(stderr, "autodig-emulator: %s\n\n%s", why.c_str(), kUsage);
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  std::string machine = autodig::core::AssetPath("machines/real.yaml");
  std::string link;
  std::vector<std::string> args(argv + 1, argv + argc);
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "--help" || a == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    }
    if (a == "--machine" || a == "--link") {
      if (i + 1 >= args.size()) return Usage(a + " needs a value");
      (a == "--machine" ? machine : link) = args[++i];
    } else if (a.rfind("--machine=", 0) == 0) {
      machine = a.substr(10);
    } else if (a.rfind("--link=", 0) == 0) {
      link = a.substr(7);
    } else {
      return Usage("unknown argument '" + a + "' (known: --machine, --link, --help)");
    }
  }
  try {
    autodig::hydraulics::MachineParams params = autodig::hydraulics::LoadMachineParams(machine);
    autodig::deploy::PtyPair pty = autodig::deploy::OpenPty();
    if (!link.empty()) {
      char buf[8];
      if (::readlink(link.c_str(), buf, sizeof buf) >= 0) {
        ::unlink(link.c_str());  // a symlink from an earlier run
      } else if (errno != ENOENT) {
        throw std::runtime_error("--link " + link + ": exists and is not a symlink");
      }
      if (::symlink(pty.slave_path.c_str(), link.c_str()) != 0)
        throw std::runtime_error("--link " + link +
                                 ": cannot create the symlink: " + std::strerror(errno));
    }
    // Block the stop signals before the emulator's thread starts, so that it inherits the mask
    // and this thread alone takes them in sigwait.
    sigset_t stop_signals;
    sigemptyset(&stop_signals);
    sigaddset(&stop_signals, SIGINT);
    sigaddset(&stop_signals, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);

    autodig::deploy::Stm32Emulator emu(params, std::move(pty.master));
    emu.Start();
    std::printf("pty: %s\n", pty.slave_path.c_str());
    if (!link.empty()) std::printf("link: %s -> %s\n", link.c_str(), pty.slave_path.c_str());
    std::printf("machine: %s\n", machine.c_str());
    std::fflush(stdout);
    int sig = 0;
    sigwait(&stop_signals, &sig);
    emu.Stop();
    if (!link.empty()) ::unlink(link.c_str());
    const auto snap = emu.snapshot();
    std::printf("stopped (%s): %u control periods, %u commands, %u malformed lines\n",
                sig == SIGINT ? "SIGINT" : "SIGTERM", snap.control_seq, snap.commands_received,
                snap.malformed_lines);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "autodig-emulator: %s\n", e.what());
    return 1;
  }
}
