// The trainer's SegmentCollector: what it holds of a dataset between messages, and training
// from it once complete.
#include <gtest/gtest.h>

#include "collector_fixtures.hpp"
#include "coteach/wire/training.hpp"
#include "coteach/core/policy.hpp"
#include "coteach/io/policy_yaml.hpp"
#include "segment_collector.hpp"

namespace coteach {
namespace {

using Dataset = test::CollectorDataset;

// The trainer trains from the messages exactly what training in one process gives.
TEST(SegmentCollector, TrainsFromCompleteMessagesWhatOfflineTrainingGives) {
  const Dataset data;
  const PolicyParams params;
  const SegmentationModel model = fit_segmentation(data.robot, data.demos, params.segmentation);
  const msg::SegmentationModel wire = wire::model_message(model, data.robot, "data", 1, 1);
  trainer::SegmentCollector c;
  EXPECT_TRUE(c.announce(data.announcement(1)));
  EXPECT_TRUE(c.add(wire));
  std::vector<SegmentedDemo> segmented;
  for (std::size_t i = 0; i < data.demos.size(); ++i) {
    segmented.push_back(segment_for_training(model, data.demos[i], i));
    EXPECT_FALSE(c.complete()) << "segments of demo " << i << " still missing";
    c.add(wire::segments_message(segmented.back(), data.robot.dof(), "data", 1, 1,
                                wire.model_hash(), i));
  }
  ASSERT_TRUE(c.complete());
  InstructionPolicy offline = train_policy_from_segments(data.robot, model, segmented, params);
  offline.robot_hash = io::robot_hash(data.robot);
  const trainer::TrainedText t = c.train(params);
  EXPECT_EQ(t.text, io::policy_to_yaml(offline));
  EXPECT_EQ(t.content_hash, io::policy_text_hash(t.text));

  // Segments of another model (a re-segmentation under way) do not complete the set.
  msg::DemoSegments other = wire::segments_message(segmented[0], data.robot.dof(), "data", 1, 2,
                                                  std::string(64, 'f'), 0);
  c.add(other);
  EXPECT_FALSE(c.complete());
  // Older segments never replace newer ones; a newer announcement waits for its own model.
  EXPECT_FALSE(c.add(wire::segments_message(segmented[0], data.robot.dof(), "data", 0, 0,
                                           wire.model_hash(), 0)));
  EXPECT_TRUE(c.announce(data.announcement(2)));
  EXPECT_FALSE(c.complete()) << "the model is of revision 1";
}

}  // namespace
}  // namespace coteach
