#include "cli.h"

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <sstream>
#include <stdexcept>

namespace autodig::apps {

Args& Args::Opt(const std::string& name, const std::string& default_value, const std::string& help,
                int arity) {
  flags_.push_back({name, help, default_value, false, arity});
  return *this;
}
Args& Args::Bool(const std::string& name, const std::string& help) {
  flags_.push_back({name, help, "", true, 0});
  return *this;
}

const Args::Flag* Args::Find(const std::string& name) const {
  for (const auto& f : flags_)
    if (f.name == name) return &f;
  return nullptr;
}

bool Args::Parse(const std::vector<std::string>& argv) {
  for (std::size_t i = 0; i < argv.size(); ++i) {
    std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      std::printf("%s", Usage().c_str());
      return false;
    }
    if (a.rfind("--", 0) != 0) {
      positional_.push_back(a);
      continue;
    }
    std::string name = a.substr(2), inline_value;
    bool has_inline = false;
    if (auto eq = name.find('='); eq != std::string::npos) {
      inline_value = name.substr(eq + 1);
      name = name.substr(0, eq);
      has_inline = true;
    }
    const Flag* f = Find(name);
    if (!f)
      throw std::invalid_argument("autodig " + command_ + ": unknown option --" + name +
                                  " (see --help)");
    auto& vals = values_[name];
    vals.clear();
    if (f->is_bool) {
      if (has_inline) throw std::invalid_argument("--" + name + " takes no value");
      vals.push_back("1");
      continue;
    }
    if (has_inline) {
      if (f->arity != 1)
        throw std::invalid_argument("--" + name + " takes " + std::to_string(f->arity) + " values");
      vals.push_back(inline_value);
      continue;
    }
    for (int k = 0; k < f->arity; ++k) {
      if (i + 1 >= argv.size())
        throw std::invalid_argument("autodig " + command_ + ": --" + name + " needs " +
                                    std::to_string(f->arity) + " value(s)");
      vals.push_back(argv[++i]);
    }
  }
  return true;
}

bool Args::Has(const std::string& name) const { return values_.count(name) > 0; }

std::vector<std::string> Args::GetAll(const std::string& name) const {
  auto it = values_.find(name);
  if (it != values_.end()) return it->second;
  const Flag* f = Find(name);
  if (!f) throw std::logic_error("undeclared option --" + name);
  if (f->default_value.empty()) return {};
  std::vector<std::string> out;
  std::istringstream ss(f->default_value);
  for (std::string tok; ss >> tok;) out.push_back(tok);
  return out;
}

std::string Args::Get(const std::string& name) const {
  auto it = values_.find(name);
  if (it != values_.end()) return it->second.empty() ? "" : it->second[0];
  const Flag* f = Find(name);
  if (!f) throw std::logic_error("undeclared option --" + name);
  return f->default_value;
}

double Args::GetDouble(const std::string& name) const {
  std::string v = Get(name);
  try {
    std::size_t used = 0;
    double x = std::stod(v, &used);
    if (used != v.size()) throw std::invalid_argument("");
    return x;
  } catch (const std::exception&) {
    throw std::invalid_argument("--" + name + ": expected a number, got '" + v + "'");
  }
}

long long Args::GetInt(const std::string& name) const {
  std::string v = Get(name);
  try {
    std::size_t used = 0;
    // Accept 2e6-style counts.
    double x = std::stod(v, &used);
    if (used != v.size() || x != double((long long)x)) throw std::invalid_argument("");
    return (long long)x;
  } catch (const std::exception&) {
    throw std::invalid_argument("--" + name + ": expected an integer, got '" + v + "'");
  }
}

std::string Args::Usage() const {
  std::ostringstream out;
  out << "usage: autodig " << command_ << " [options]\n\n" << summary_ << "\n\noptions:\n";
  for (const auto& f : flags_) {
    std::string left = "  --" + f.name;
    if (!f.is_bool) left += f.arity == 1 ? " V" : " V x" + std::to_string(f.arity);
    out << left;
    for (std::size_t pad = left.size(); pad < 24; ++pad) out << ' ';
    out << " " << f.help;
    if (!f.default_value.empty()) out << " (default: " << f.default_value << ")";
    out << "\n";
  }
  out << "  --help                 show this help\n";
  return out.str();
}

std::vector<Subcommand>& Registry() {
  static std::vector<Subcommand> r;
  return r;
}

Register::Register(std::string name, std::string summary,
                   std::function<int(const std::vector<std::string>&)> run) {
  Registry().push_back({std::move(name), std::move(summary), std::move(run)});
}

double NowSeconds() {
  using namespace std::chrono;
  return duration<double>(steady_clock::now().time_since_epoch()).count();
}

Progress::Progress(std::string label, double total)
    : label_(std::move(label)), total_(total), start_s_(NowSeconds()), tty_(::isatty(2)) {}

void Progress::Update(double done, const std::string& extra) {
  double now = NowSeconds();
  if (now - last_print_s_ < (tty_ ? 0.2 : 10.0) && done < total_) return;
  last_print_s_ = now;
  double el = now - start_s_, rate = done / std::max(el, 1e-9);
  double eta = rate > 0 ? (total_ - done) / rate : 0;
  double frac = total_ > 0 ? done / total_ : 1;
  char line[512];
  if (tty_) {
    int w = 24, fill = int(frac * w + 0.5);
    std::string bar(fill, '#');
    bar += std::string(w - fill, '.');
    std::snprintf(line, sizeof line, "\r%s [%s] %5.1f%% %.0f/s ETA %4.0fs %s\033[K", label_.c_str(),
                  bar.c_str(), 100 * frac, rate, eta, extra.c_str());
  } else {
    std::snprintf(line, sizeof line, "%s %5.1f%% %.0f/s ETA %.0fs %s\n", label_.c_str(), 100 * frac,
                  rate, eta, extra.c_str());
  }
  std::fputs(line, stderr);
  std::fflush(stderr);
}

void Progress::Finish(const std::string& extra) {
  last_print_s_ = -1e9;
  Update(total_, extra);
  if (tty_) std::fputs("\n", stderr);
}

}  // namespace autodig::apps
