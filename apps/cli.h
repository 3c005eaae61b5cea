// The `autodig` command line: a registry of thin subcommands over the libraries.
#pragma once

#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace autodig::apps {

// Minimal flag parser: `--name value`, `--name=value`, boolean `--name`, positional args.
// Unknown flags are errors that list the known ones.
class Args {
 public:
  struct Flag {
    std::string name, help, default_value;
    bool is_bool = false;
    int arity = 1;  // values per flag (e.g. --target X Y Z has 3)
  };
  Args(std::string command, std::string summary)
      : command_(std::move(command)), summary_(std::move(summary)) {}

  Args& Opt(const std::string& name, const std::string& default_value, const std::string& help,
            int arity = 1);
  Args& Bool(const std::string& name, const std::string& help);
  // Parses argv; on --help prints usage and returns false (exit 0); throws on bad input.
  bool Parse(const std::vector<std::string>& argv);

  std::string Get(const std::string& name) const;
  std::vector<std::string> GetAll(const std::string& name) const;
  double GetDouble(const std::string& name) const;
  long long GetInt(const std::string& name) const;
  bool Has(const std::string& name) const;  // given on the command line (or a bool set)
  bool GetBool(const std::string& name) const { return Has(name); }
  const std::vector<std::string>& positional() const { return positional_; }
  std::string Usage() const;

 private:
  const Flag* Find(const std::string& name) const;
  std::string command_, summary_;
  std::vector<Flag> flags_;
  std::map<std::string, std::vector<std::string>> values_;
  std::vector<std::string> positional_;
};

struct Subcommand {
  std::string name;     // e.g. "sim" or "eval tracker"
  std::string summary;  // one line for `autodig --help`
  std::function<int(const std::vector<std::string>&)> run;
};

// Registers a subcommand at static-init time.
struct Register {
  Register(std::string name, std::string summary,
           std::function<int(const std::vector<std::string>&)> run);
};
std::vector<Subcommand>& Registry();

// A terminal progress line (rate, ETA) that degrades to plain lines when not on a TTY.
class Progress {
 public:
  Progress(std::string label, double total);
  void Update(double done, const std::string& extra = "");
  void Finish(const std::string& extra = "");

 private:
  std::string label_;
  double total_;
  double start_s_;
  double last_print_s_ = -1e9;
  bool tty_;
};

double NowSeconds();

}  // namespace autodig::apps
