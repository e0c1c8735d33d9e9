// The wire form of the segmentation model (coteach/wire/training.hpp): what the segmenter publishes
// and the trainer accepts only when the hash it carries matches its numbers. Pure conversions on
// the message types, no DDS traffic.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>

#include "core_fixtures.hpp"
#include "coteach/wire/training.hpp"

namespace coteach::wire {
namespace {

// Hand-made: joint 0 moved both ways, joint 1 never moved negatively (synthetic class).
SegmentationModel hand_model() {
  SegmentationModel m;
  m.params.eta = 0.4;
  m.params.min_duration = 0.12;
  m.params.min_motion_fraction = 0.07;
  m.params.max_iterations = 150;
  m.params.class_fit = ClassFit::kEm;
  JointClassModel a;
  a.classes = {Gaussian1d{0.5, 0.0025, 0.3}, Gaussian1d{0.001, 1e-4, 0.45},
               Gaussian1d{-0.45, 0.003, 0.25}};
  a.iterations = 7;
  JointClassModel b;
  b.classes = {Gaussian1d{0.3, 0.001, 0.2}, Gaussian1d{0.0, 4e-5, 0.8},
               Gaussian1d{-0.2, 0.01, 1e-3}};
  b.synthetic = {false, false, true};
  b.iterations = 4;
  m.joints = {a, b};
  return m;
}

// The receiver's error text, or "" when it accepts the message.
std::string rejection(const msg::SegmentationModel& m, const RobotModel& robot) {
  try {
    model_from_message(m, robot);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(WireModel, RoundTripKeepsEveryNumber) {
  const RobotModel robot = test::planar_robot(2);
  const SegmentationModel model = hand_model();
  const msg::SegmentationModel m = model_message(model, robot, "site-a", 3, 7);
  EXPECT_EQ(m.dataset(), "site-a");
  EXPECT_EQ(m.dataset_revision(), 3u);
  EXPECT_EQ(m.revision(), 7u);
  EXPECT_EQ(m.robot_name(), robot.name);
  EXPECT_EQ(m.model_hash(), segmentation_model_hash(model));
  EXPECT_EQ(m.model_hash().size(), 64u);  // sha256, hex
  ASSERT_EQ(m.joints().size(), 2u);
  EXPECT_EQ(m.joints()[1].joint(), "j1");
  const SegmentationModel back = model_from_message(m, robot);
  EXPECT_EQ(back.params.eta, 0.4);
  EXPECT_EQ(back.params.min_duration, 0.12);
  EXPECT_EQ(back.params.min_motion_fraction, 0.07);
  EXPECT_EQ(back.params.max_iterations, 150);
  EXPECT_EQ(m.class_fit(), "em");
  EXPECT_EQ(back.params.class_fit, ClassFit::kEm);
  ASSERT_EQ(back.dof(), 2u);
  for (std::size_t j = 0; j < 2; ++j) {
    for (std::size_t k = 0; k < 3; ++k) {
      EXPECT_EQ(back.joints[j].classes[k].mean, model.joints[j].classes[k].mean);
      EXPECT_EQ(back.joints[j].classes[k].variance, model.joints[j].classes[k].variance);
      EXPECT_EQ(back.joints[j].classes[k].weight, model.joints[j].classes[k].weight);
      EXPECT_EQ(back.joints[j].synthetic[k], model.joints[j].synthetic[k]);
    }
    EXPECT_EQ(back.joints[j].iterations, model.joints[j].iterations);
  }
  EXPECT_EQ(segmentation_model_hash(back), m.model_hash());
}

// Any number changed in transit, by as little as one ulp, and the hash no longer matches: the
// trainer must not train on a model that is not the one the segmenter fitted.
TEST(WireModel, AnyChangedNumberFailsTheHashCheck) {
  const RobotModel robot = test::planar_robot(2);
  const msg::SegmentationModel good = model_message(hand_model(), robot, "site-a", 3, 7);
  const std::vector<std::pair<const char*, std::function<void(msg::SegmentationModel&)>>> edits{
      {"eta", [](auto& m) { m.eta(0.41); }},
      {"min_duration", [](auto& m) { m.min_duration(0.16); }},
      {"min_motion_fraction", [](auto& m) { m.min_motion_fraction(0.05); }},
      {"max_iterations", [](auto& m) { m.max_iterations(200); }},
      {"class_fit", [](auto& m) { m.class_fit("kmeans"); }},
      {"mean by one ulp",
       [](auto& m) {
         double& x = m.joints()[0].mean()[0];
         x = std::nextafter(x, 1.0);
       }},
      {"variance", [](auto& m) { m.joints()[1].variance()[2] = 0.02; }},
      {"weight", [](auto& m) { m.joints()[0].weight()[1] = 0.5; }},
      {"synthetic flag", [](auto& m) { m.joints()[1].synthetic()[2] = false; }},
      {"iterations", [](auto& m) { m.joints()[0].iterations(8); }},
  };
  for (const auto& [what, edit] : edits) {
    msg::SegmentationModel m = good;
    edit(m);
    EXPECT_EQ(rejection(m, robot), "segmentation model hash does not match its numbers") << what;
  }
  // The untouched message passes.
  EXPECT_EQ(rejection(good, robot), "");
}

TEST(WireModel, RejectsAModelThatDoesNotFitTheRobot) {
  const RobotModel robot = test::planar_robot(2);
  const msg::SegmentationModel good = model_message(hand_model(), robot, "site-a", 3, 7);
  EXPECT_EQ(rejection(good, test::planar_robot(3)),
            "segmentation model has 2 joints, robot 'planar-3' 3");
  msg::SegmentationModel renamed = good;
  renamed.joints()[1].joint("boom");
  EXPECT_EQ(rejection(renamed, robot), "segmentation model joint 1 is 'boom', robot joint 'j1'");
  msg::SegmentationModel nan = good;
  nan.joints()[0].mean()[1] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(rejection(nan, robot),
            "segmentation model joint 'j0' has a non-finite mean or a variance <= 0");
  msg::SegmentationModel fit = good;
  fit.class_fit("");
  EXPECT_EQ(rejection(fit, robot), "segmentation model class_fit '' is neither 'kmeans' nor 'em'");
  msg::SegmentationModel zero = good;
  zero.joints()[1].variance()[0] = 0.0;
  EXPECT_EQ(rejection(zero, robot),
            "segmentation model joint 'j1' has a non-finite mean or a variance <= 0");
}

}  // namespace
}  // namespace coteach::wire
