// Progress reporting for long training jobs: a one-line bar on a terminal, plain lines
// otherwise; the CSV log and the learning-curve PNG.
#pragma once

#include <cstdio>
#include <string>
#include <vector>

#include "autodig/training/ppo_trainer.h"

namespace autodig::training {

// On a TTY: a progress bar redrawn in place (steps/s, ETA, return, success). Otherwise one plain
// line every `every` updates (and always the last).
class ProgressPrinter {
 public:
  explicit ProgressPrinter(std::FILE* out = stderr, int every = 10);
  // Forces the plain or TTY mode (tests).
  ProgressPrinter(std::FILE* out, int every, bool tty);
  void operator()(const TrainProgress& p);
  // Ends the in-place line on a TTY.
  void Finish();

 private:
  std::FILE* out_;
  int every_;
  bool tty_;
  bool open_line_ = false;
};

// "1h02m", "3m05s", "12s".
std::string FormatDuration(double seconds);
// One-line summary used by both modes.
std::string FormatProgress(const TrainProgress& p);

// Header plus one row per update.
std::string ProgressCsv(const std::vector<TrainProgress>& history);
void WriteProgressCsv(const std::string& path, const std::vector<TrainProgress>& history);
// Reads a progress.csv back (update, steps, elapsed, return, success); throws naming the file
// and row for anything malformed.
std::vector<TrainProgress> ReadProgressCsv(const std::string& path);

// Two panels (mean episode return, success rate) against env steps, written atomically.
void WriteLearningCurvePng(const std::string& path, const std::vector<TrainProgress>& history,
                           const std::string& title = "PPO learning curve");

// The same two panels for several runs (a seed study): the mean over the runs at each update,
// with a band from the lowest to the highest run.
void WriteSeedCurvesPng(const std::string& path,
                        const std::vector<std::vector<TrainProgress>>& runs,
                        const std::string& title = "PPO learning curves");

}  // namespace autodig::training
