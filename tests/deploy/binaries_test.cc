// deploy/tools: autodig-emulator and autodig-deploy run as processes, and autodig-deploy's
// dependencies (no MuJoCo, no OSMesa).
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <regex>
#include <string>
#include <thread>

#include "proc_util.h"

namespace {

using autodig::deploy::testing::ProcResult;
using autodig::deploy::testing::Shell;

// The emulator as a child process; its stdout through a pipe.
class EmulatorProcess {
 public:
  explicit EmulatorProcess(const std::string& link) {
    int fds[2];
    if (::pipe(fds) != 0) return;
    pid_ = ::fork();
    if (pid_ == 0) {
      ::dup2(fds[1], 1);
      ::close(fds[0]);
      ::close(fds[1]);
      ::execl(AUTODIG_EMULATOR_BIN, AUTODIG_EMULATOR_BIN, "--link", link.c_str(), (char*)nullptr);
      ::_exit(127);
    }
    ::close(fds[1]);
    out_ = ::fdopen(fds[0], "r");
  }
  ~EmulatorProcess() {
    if (pid_ > 0 && !waited_) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
    if (out_) std::fclose(out_);
  }
  std::string ReadLine() {
    char buf[512];
    if (!out_ || !std::fgets(buf, sizeof buf, out_)) return {};
    std::string s(buf);
    if (!s.empty() && s.back() == '\n') s.pop_back();
    return s;
  }
  // SIGTERM, then the exit status and the rest of its output.
  ProcResult Terminate() {
    ProcResult r;
    ::kill(pid_, SIGTERM);
    for (std::string l; !(l = ReadLine()).empty();) r.out += l + "\n";
    int st = 0;
    ::waitpid(pid_, &st, 0);
    waited_ = true;
    r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
    return r;
  }
  bool started() const { return pid_ > 0 && out_; }

 private:
  pid_t pid_ = -1;
  FILE* out_ = nullptr;
  bool waited_ = false;
};

std::string TempLink() { return "/tmp/autodig-deploy-test-link." + std::to_string(::getpid()); }

TEST(Binaries, EmulatorThenCheckOverItsPty) {
  const std::string link = TempLink();
  EmulatorProcess emu(link);
  ASSERT_TRUE(emu.started());
  const std::string first = emu.ReadLine();
  ASSERT_EQ(first.rfind("pty: /dev/pts/", 0), 0u) << first;
  const std::string pty = first.substr(5);
  EXPECT_EQ(emu.ReadLine(), "link: " + link + " -> " + pty);
  char target[256] = {};
  ASSERT_GT(::readlink(link.c_str(), target, sizeof target - 1), 0);
  EXPECT_EQ(std::string(target), pty);

  const ProcResult check = Shell(std::string(AUTODIG_DEPLOY_BIN) + " check --port " + pty);
  EXPECT_EQ(check.status, 0) << check.out;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(check.out, m, std::regex(R"(\(([0-9.]+) rows/s\))"))) << check.out;
  EXPECT_NEAR(std::stod(m[1]), 20.0, 2.0) << check.out;
  EXPECT_NE(check.out.find("control_mode 3 (safe zero), estop 0, fault_flags 0x0"),
            std::string::npos)
      << check.out;
  ASSERT_TRUE(std::regex_search(check.out, m,
                                std::regex(R"(claim: velocity mode acknowledged in ([0-9.]+) ms)")))
      << check.out;
  EXPECT_LT(std::stod(m[1]), 120.0);
  EXPECT_NE(check.out.find("watchdog: safe zero"), std::string::npos) << check.out;
  EXPECT_NE(check.out.find("check: OK"), std::string::npos) << check.out;

  // Again at once, through the symlink: the first check's watchdog timeout left the controller
  // in its idle state (fault_flags 0x10, command_timed_out 1), which is no fault.
  const ProcResult again =
      Shell(std::string(AUTODIG_DEPLOY_BIN) + " check --duration 0.5 --port " + link);
  EXPECT_EQ(again.status, 0) << again.out;
  EXPECT_NE(again.out.find("control_mode 3 (safe zero), estop 0, fault_flags 0x10 (0x10: idle "
                           "after a command), command_timed_out 1"),
            std::string::npos)
      << again.out;
  EXPECT_NE(again.out.find("claim: velocity mode acknowledged"), std::string::npos) << again.out;
  EXPECT_NE(again.out.find("check: OK"), std::string::npos) << again.out;
  // And a third time.
  const ProcResult third =
      Shell(std::string(AUTODIG_DEPLOY_BIN) + " check --duration 0.3 --port " + pty);
  EXPECT_EQ(third.status, 0) << third.out;

  const ProcResult end = emu.Terminate();
  EXPECT_EQ(end.status, 0) << end.out;
  EXPECT_NE(end.out.find("stopped (SIGTERM)"), std::string::npos) << end.out;
  EXPECT_NE(::access(link.c_str(), F_OK), 0) << "the symlink should be removed on exit";
}

TEST(Binaries, HelpAndUsageErrors) {
  ProcResult r = Shell(std::string(AUTODIG_DEPLOY_BIN) + " --help");
  EXPECT_EQ(r.status, 0);
  EXPECT_NE(r.out.find("check --port DEV"), std::string::npos) << r.out;
  r = Shell(std::string(AUTODIG_EMULATOR_BIN) + " --help");
  EXPECT_EQ(r.status, 0);
  EXPECT_NE(r.out.find("--machine FILE"), std::string::npos) << r.out;
  r = Shell(std::string(AUTODIG_DEPLOY_BIN) + " check");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("--port DEV is required"), std::string::npos) << r.out;
  r = Shell(std::string(AUTODIG_DEPLOY_BIN) + " frobnicate");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("unknown command 'frobnicate'"), std::string::npos) << r.out;
  r = Shell(std::string(AUTODIG_DEPLOY_BIN) + " check --port /dev/autodig-no-such-port");
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.out.find("cannot open /dev/autodig-no-such-port"), std::string::npos) << r.out;
  r = Shell(std::string(AUTODIG_DEPLOY_BIN) + " check --port /dev/null --duration x");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("--duration"), std::string::npos) << r.out;
  r = Shell(std::string(AUTODIG_EMULATOR_BIN) + " --machine /nonexistent.yaml");
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.out.find("/nonexistent.yaml"), std::string::npos) << r.out;
}

TEST(Binaries, CheckWithoutTelemetryFails) {
  // A pty nobody drives: no rows.
  int master = ::posix_openpt(O_RDWR | O_NOCTTY);
  ASSERT_GE(master, 0);
  ASSERT_EQ(::grantpt(master), 0);
  ASSERT_EQ(::unlockpt(master), 0);
  const std::string pty = ::ptsname(master);
  const ProcResult r =
      Shell(std::string(AUTODIG_DEPLOY_BIN) + " check --duration 0.3 --port " + pty);
  ::close(master);
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("no rows"), std::string::npos) << r.out;
}

TEST(Binaries, DeployDoesNotLinkTheSimulator) {
  const ProcResult r = Shell(std::string("ldd ") + AUTODIG_DEPLOY_BIN);
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("libc.so"), std::string::npos) << r.out;  // ldd did list libraries
  for (const char* lib : {"mujoco", "OSMesa", "libGL", "glfw"})
    EXPECT_EQ(r.out.find(lib), std::string::npos) << lib << " in:\n" << r.out;
}

}  // namespace
