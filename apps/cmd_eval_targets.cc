// autodig eval targets: the paper's offline target-stability study (Table I, Fig. 3) over the
// recorded static sequences in a folder: Highest, Spatial Only and the Temporal Target
// Selector, history reset per sequence.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "autodig/core/files.h"
#include "autodig/eval/target_study.h"
#include "cli.h"

namespace autodig::apps {
namespace {

int EvalTargets(const std::vector<std::string>& argv) {
  Args args("eval targets",
            "Runs the three target selectors over every sequence file (*.seq) in a folder and\n"
            "prints Table I (jumps, outputs), the frozen-candidate variants and timing.\n"
            "Record the sequences with scripts/record-target-sequences.sh DIR or autodig record "
            "terrain.");
  args.Opt("sequences", "", "folder of sequence files (*.seq), required")
      .Opt("json", "", "write the results as JSON")
      .Opt("plots", "", "folder for target_selections.png (Fig. 3)")
      .Opt("study", core::AssetPath("perception/target_study.yaml"), "study settings")
      .Opt("selector", core::AssetPath("perception/selector.yaml"), "selector settings");
  if (!args.Parse(argv)) return 0;
  namespace fs = std::filesystem;
  const std::string dir = args.Get("sequences");
  if (dir.empty()) throw std::invalid_argument("--sequences DIR is required");
  if (!fs::is_directory(dir))
    throw std::invalid_argument("--sequences: " + dir + " is not a folder");
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_regular_file() && e.path().extension() == ".seq") files.push_back(e.path().string());
  std::sort(files.begin(), files.end());
  if (files.empty())
    throw std::invalid_argument("--sequences: no *.seq files in " + dir +
                                " (record them with scripts/record-target-sequences.sh " + dir +
                                ")");
  const eval::StudyOptions options =
      eval::LoadStudyOptions(args.Get("study"), args.Get("selector"));
  std::vector<perception::Sequence> seqs;
  for (const std::string& f : files) seqs.push_back(perception::ReadSequence(f));
  eval::StudyResult result = eval::RunTargetStudy(seqs, options);
  for (std::size_t i = 0; i < files.size(); ++i) result.sequences[i].file = files[i];
  eval::PrintTable(result, std::cout);
  if (!args.Get("json").empty()) {
    eval::WriteJson(result, args.Get("json"));
    std::printf("json -> %s\n", args.Get("json").c_str());
  }
  if (!args.Get("plots").empty())
    std::printf("plot -> %s\n", eval::WritePlots(result, seqs, args.Get("plots")).c_str());
  return 0;
}

Register reg_eval_targets("eval targets",
                          "offline target-stability study over recorded sequences (Table I)",
                          EvalTargets);

}  // namespace
}  // namespace autodig::apps
