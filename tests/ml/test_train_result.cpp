// What `trj train` reports at its end (TrainResult): the JSON of --result round-trips,
// and the log's loss summary describes what was trained — complete epochs, the
// unfinished one, or nothing — never a 0 that stands for "no epoch completed".
#include <gtest/gtest.h>

#include "trj/train/trainer.hpp"

using namespace trj;

TEST(TrainResult, SummaryNamesCompleteAndUnfinishedEpochs) {
  TrainResult r;
  EXPECT_EQ(describeVertexLoss(r), "no step trained");
  // Fewer steps than an epoch: the windows trained, not "first epoch 0, last 0".
  r.partialEpochWindows = 40;
  r.partialEpochVertexLoss = 2.5e-4;
  EXPECT_EQ(describeVertexLoss(r), "mean vertex loss 0.00025 over the 40 windows of epoch 1 (unfinished)");
  r.epochs = 1;
  r.firstEpochVertexLoss = r.lastEpochVertexLoss = 3e-4;
  EXPECT_EQ(describeVertexLoss(r), "mean vertex loss of its one epoch 0.0003; 0.00025 over the 40 windows of epoch 2 (unfinished)");
  r.epochs = 3;
  r.lastEpochVertexLoss = 1e-4;
  r.partialEpochWindows = 0;
  EXPECT_EQ(describeVertexLoss(r), "mean vertex loss first epoch 0.0003, last epoch 0.0001");
}

TEST(TrainResult, JsonRoundTripsAndOlderResultsStillRead) {
  TrainResult r;
  r.steps = 17, r.epochs = 2, r.seconds = 3.5, r.firstEpochVertexLoss = 2e-4, r.lastEpochVertexLoss = 1e-4;
  r.partialEpochWindows = 5, r.partialEpochVertexLoss = 9e-5, r.earlyStopped = true, r.runDir = "runs/x";
  const TrainResult back = trainResultFromJson(trainResultToJson(r), "result.json");
  EXPECT_EQ(back.steps, 17);
  EXPECT_EQ(back.epochs, 2);
  EXPECT_EQ(back.partialEpochWindows, 5);
  EXPECT_DOUBLE_EQ(back.partialEpochVertexLoss, 9e-5);
  EXPECT_EQ(describeVertexLoss(back), describeVertexLoss(r));
  nlohmann::json old = trainResultToJson(r);
  old.erase("partial_epoch_windows");
  old.erase("partial_epoch_vertex_loss");
  EXPECT_EQ(trainResultFromJson(old, "old.json").partialEpochWindows, 0);
  old.erase("steps");
  EXPECT_THROW(trainResultFromJson(old, "old.json"), InputError);
}
