// The trainer's SegmentCollector: what it holds of a dataset between messages, and training
// from it once complete.
#include <gtest/gtest.h>

#include <cmath>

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

// The joint positions where segments start cross the wire unchanged (the edges' joint
// arrivals come from them); a message with the wrong number of them, or a non-finite one, is
// refused with the segment named; none at all is accepted (segments of an older segmenter).
TEST(SegmentCollector, SegmentStartPositionsCrossTheWireOrAreRefused) {
  const Dataset data;
  const PolicyParams params;
  const SegmentationModel model = fit_segmentation(data.robot, data.demos, params.segmentation);
  const SegmentedDemo d = segment_for_training(model, data.demos[0], 0);
  const std::size_t dof = data.robot.dof();
  msg::DemoSegments m = wire::segments_message(d, dof, "data", 1, 1, std::string(64, 'a'), 0);
  const SegmentedDemo back = wire::segmented_from_message(m, dof);
  ASSERT_EQ(back.segments.size(), d.segments.size());
  for (std::size_t i = 0; i < d.segments.size(); ++i) {
    ASSERT_EQ(back.segments[i].start_position.size(), static_cast<Eigen::Index>(dof));
    EXPECT_EQ(back.segments[i].start_position, d.segments[i].start_position);
  }
  msg::DemoSegments short_one = m;
  short_one.segments()[2].start_position().pop_back();
  try {
    wire::segmented_from_message(short_one, dof);
    ADD_FAILURE() << "a start position of the wrong size was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("segment 2: start position needs"), std::string::npos)
        << e.what();
  }
  msg::DemoSegments nan_one = m;
  nan_one.segments()[1].start_position()[0] = std::nan("");
  EXPECT_THROW(wire::segmented_from_message(nan_one, dof), std::invalid_argument);
  msg::DemoSegments none = m;
  for (auto& s : none.segments()) s.start_position().clear();
  for (const Segment& s : wire::segmented_from_message(none, dof).segments) {
    EXPECT_EQ(s.start_position.size(), 0);
  }
}

}  // namespace
}  // namespace coteach
