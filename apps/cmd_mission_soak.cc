// autodig mission soak: many consecutive simulated scoops on one site, the pile reset only when
// it is used up (the selector finds no target, or three scoops in a row bring almost nothing).
// Checks what a long run must keep: no failed stage, no MuJoCo warning, the soil's mass conserved
// to the quantum between resets, every handoff confirmed, finite machine state, and memory that
// stays flat (resident set size sampled as it goes). Prints a line every ten scoops and a summary;
// --json writes every scoop.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>

#include "autodig/core/files.h"
#include "autodig/sim/mujoco_util.h"
#include "cli.h"
#include "json.h"
#include "sim_site.h"

namespace autodig::apps {
namespace {

// Resident set size of this process [MiB] (/proc/self/statm's second field, in pages).
double ResidentMiB() {
  std::ifstream in("/proc/self/statm");
  long size = 0, resident = 0;
  if (!(in >> size >> resident)) return std::nan("");
  return double(resident) * double(::sysconf(_SC_PAGESIZE)) / (1024.0 * 1024.0);
}

struct SoakScoop {
  int index = 0;  // 1-based over the soak
  int pile = 0;   // which reset pile (0 = the first)
  mission::ScoopReport report;
  double rss_mib = 0;
  long mujoco_warnings = 0;  // new during this scoop
  bool state_finite = true;
};

bool Finite(const core::MachineState& s) {
  for (int a = 0; a < 3; ++a)
    if (!std::isfinite(s.cyl_pos_m[std::size_t(a)]) ||
        !std::isfinite(s.cyl_vel_mps[std::size_t(a)]))
      return false;
  return std::isfinite(s.swing_rad) && std::isfinite(s.swing_rate_radps) && s.tip_pos_m.allFinite();
}

int MissionSoak(const std::vector<std::string>& argv) {
  Args args("mission soak",
            "A long simulated run: --scoops consecutive scoops (select, approach, dig, transport,\n"
            "dump, weigh) on one pile, reset only when it is used up (no target, or three scoops\n"
            "in a row below --exhausted-kg). Fails on any failed stage, MuJoCo warning, soil mass "
            "not conserved to the\n"
            "quantum, unconfirmed handoff or non-finite state; reports resident memory at the\n"
            "start and end.");
  args.Opt("scoops", "100", "scoops in the soak")
      .Opt("dig", "reference", "dig skill: reference | fixed | act (with --act-policy)")
      .Opt("selector", "temporal", "target selector: temporal | spatial | highest")
      .Opt("seed", "1", "seed of the first pile (each reset uses the next)")
      .Opt("exhausted-kg", "1.0",
           "a pile is used up after three scoops in a row below this payload [kg] (or when "
           "the selector finds no target): the soak resets it")
      .Opt("json", "", "write every scoop and the summary as JSON");
  AddSimSiteOptions(&args);
  if (!args.Parse(argv)) return 0;
  sim::InstallMujocoHandlers();
  const int total = int(args.GetInt("scoops"));
  if (total < 1) throw std::invalid_argument("--scoops: expected at least 1");
  const DigChoice dig = ParseDigChoice(args.Get("dig"), "--dig");
  SimSite site(SimSiteOptionsFrom(args));
  std::unique_ptr<perception::TargetSelector> selector =
      MakeSelector(args.Get("selector"), site.selector_config());
  std::uint64_t seed = std::uint64_t(args.GetInt("seed"));
  site.Reset("level", seed);
  std::printf("mission soak: %d scoops, dig %s, selector %s, motion %s\n", total,
              args.Get("dig").c_str(), std::string(selector->name()).c_str(),
              site.rl() ? "RL Tracker" : "scripted");

  const double wall0 = NowSeconds();
  const double rss_start = ResidentMiB();
  std::vector<SoakScoop> scoops;
  std::vector<std::string> failures;
  int piles = 0, handoffs = 0, unconfirmed = 0, timeouts = 0;
  long warnings_before = sim::MujocoWarningCount();
  std::int64_t mass_errors = 0;  // quanta off the pile's initial total, summed at each reset
  double rss_after_first = std::nan(""), rss_max = rss_start, machine_s = 0, kg = 0;
  auto check_mass = [&] {
    const auto& soil = site.sim().soil();
    mass_errors += std::abs(soil.Balance().total() - soil.InitialQuanta());
  };
  const double exhausted_kg = args.GetDouble("exhausted-kg");
  int lean = 0;  // consecutive scoops below exhausted_kg on this pile
  auto new_pile = [&](const char* why) {
    check_mass();
    ++piles;
    lean = 0;
    site.Reset("level", ++seed);
    std::printf("  pile %d from seed %llu (%s)\n", piles, (unsigned long long)seed, why);
  };
  while (int(scoops.size()) < total) {
    // One scoop per scheduler run, so that each is checked (and printed) as it ends.
    mission::SchedulerConfig sc;
    sc.scoops = 1;
    sc.dig = dig.method;
    const mission::MissionReport rep =
        site.Run(sc, selector.get(), /*print_stages=*/false, dig.act);
    machine_s += rep.duration_s;
    if (rep.scoops.empty()) {
      failures.push_back("the scheduler ran no scoop: " + rep.error);
      break;
    }
    const mission::ScoopReport& r = rep.scoops.front();
    if (!r.ok && !r.target_found && r.failed_stage == "select") {
      if (piles > total) {
        failures.push_back("the pile was reset more often than there were scoops");
        break;
      }
      new_pile("no target left");  // nothing to dig: not a scoop
      continue;
    }
    SoakScoop sk;
    sk.index = int(scoops.size()) + 1;
    sk.pile = piles;
    sk.report = r;
    core::MachineState st;
    site.sim().machine().Read(&st);
    sk.state_finite = Finite(st);
    const long w = sim::MujocoWarningCount();
    sk.mujoco_warnings = w - warnings_before;
    warnings_before = w;
    sk.rss_mib = ResidentMiB();
    rss_max = std::max(rss_max, sk.rss_mib);
    if (scoops.empty()) rss_after_first = sk.rss_mib;
    for (const auto& h : r.handoffs) {
      ++handoffs;
      unconfirmed += !h.ok;
    }
    timeouts += r.approach_timed_out + r.transport_timed_out;
    kg += r.payload_kg;
    const std::string at = "scoop " + std::to_string(sk.index) + ": ";
    if (!r.ok) failures.push_back(at + r.error);
    if (!sk.state_finite) failures.push_back(at + "non-finite machine state");
    if (sk.mujoco_warnings) failures.push_back(at + "MuJoCo warnings");
    scoops.push_back(sk);
    if (sk.index % 10 == 0 || sk.index == total || !r.ok)
      std::printf("  scoop %3d  pile %d  %6.2f kg  %5.1f s  rss %.1f MiB  (%.0f s wall)%s\n",
                  sk.index, sk.pile, r.payload_kg, r.duration_s, sk.rss_mib, NowSeconds() - wall0,
                  r.ok ? "" : "  FAILED");
    std::fflush(stdout);
    lean = r.payload_kg < exhausted_kg ? lean + 1 : 0;
    if (int(scoops.size()) >= total) break;
    if (!r.ok)
      new_pile("after a failure");  // the soak goes on; the failure stays counted
    else if (lean >= 3)
      new_pile("three scoops in a row below --exhausted-kg");
  }
  check_mass();
  const double rss_end = ResidentMiB();
  const double wall = NowSeconds() - wall0;
  if (mass_errors != 0) failures.push_back("soil mass not conserved");
  if (unconfirmed) failures.push_back(std::to_string(unconfirmed) + " handoffs not confirmed");

  std::printf(
      "\nsoak: %zu scoops on %d pile(s), %.1f kg (%.2f kg per scoop), %.0f s machine time "
      "(%.1f s per scoop), %.0f s wall\n",
      scoops.size(), piles + 1, kg, scoops.empty() ? 0.0 : kg / double(scoops.size()), machine_s,
      scoops.empty() ? 0.0 : machine_s / double(scoops.size()), wall);
  std::printf(
      "  failed stages %zu, tracker stages at their time limit %d\n",
      std::count_if(scoops.begin(), scoops.end(), [](const SoakScoop& s) { return !s.report.ok; }),
      timeouts);
  std::printf("  MuJoCo warnings %ld, soil mass off by %lld quanta, handoffs %d (%d unconfirmed)\n",
              sim::MujocoWarningCount(), (long long)mass_errors, handoffs, unconfirmed);
  std::printf(
      "  resident memory: %.1f MiB at start, %.1f after the first scoop, %.1f at the end "
      "(max %.1f)\n",
      rss_start, rss_after_first, rss_end, rss_max);
  for (const auto& f : failures) std::printf("  FAILED %s\n", f.c_str());
  std::printf("%s\n", failures.empty() ? "soak: ok" : "soak: FAILED");

  if (args.Has("json")) {
    Json j;
    j.Begin()
        .Bool("ok", failures.empty())
        .Int("scoops", (long long)scoops.size())
        .Int("piles", piles + 1)
        .Num("total_kg", kg)
        .Num("machine_s", machine_s)
        .Num("wall_s", wall)
        .Int("tracker_timeouts", timeouts)
        .Int("mujoco_warnings", sim::MujocoWarningCount())
        .Int("mass_error_quanta", (long long)mass_errors)
        .Int("handoffs", handoffs)
        .Int("handoffs_unconfirmed", unconfirmed)
        .Num("rss_start_mib", rss_start)
        .Num("rss_after_first_mib", rss_after_first)
        .Num("rss_end_mib", rss_end)
        .Num("rss_max_mib", rss_max);
    j.BeginArray("failures");
    for (const auto& f : failures) j.Str("", f);
    j.EndArray();
    j.BeginArray("scoop");
    for (const auto& s : scoops)
      j.BeginObject()
          .Int("index", s.index)
          .Int("pile", s.pile)
          .Bool("ok", s.report.ok)
          .Str("error", s.report.error)
          .Num("payload_kg", s.report.payload_kg)
          .Num("duration_s", s.report.duration_s)
          .Num("transport_loss_kg", s.report.TransportLossKg())
          .Bool("approach_timed_out", s.report.approach_timed_out)
          .Bool("transport_timed_out", s.report.transport_timed_out)
          .Num("rss_mib", s.rss_mib)
          .End();
    j.EndArray().End();
    core::WriteFileAtomic(args.Get("json"), j.str());
    std::printf("wrote %s\n", args.Get("json").c_str());
  }
  return failures.empty() ? 0 : 1;
}

Register reg_soak("mission soak",
                  "many consecutive simulated scoops: stability, mass, handoffs, memory",
                  MissionSoak);

}  // namespace
}  // namespace autodig::apps
