// assets/training/act.yaml as a struct: the ACT network and its trainer (`autodig train act`).
#pragma once

#include "autodig/act/act_config.h"
#include "autodig/training/act_trainer.h"

namespace autodig::apps {

struct ActTrainFile {
  act::ActModelConfig model;
  training::ActTrainConfig train;
  template <class A>
  void Serialize(A* a) {
    a->Visit("model", &model);
    a->Visit("train", &train);
  }
};

}  // namespace autodig::apps
