// The policy server's per-robot decisions (Sessions) and its validator thread, without DDS.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <thread>

#include "policy_fixtures.hpp"
#include "policy_validator.hpp"
#include "sessions.hpp"

namespace coteach::policy_server {
namespace {

class SessionsTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    robot_ = new RobotModel(sim::default_excavator());
    a_ = new test::TrainedPolicy(test::train_test_policy(*robot_, 21));
    b_ = new test::TrainedPolicy(test::train_test_policy(*robot_, 22));
  }
  static void TearDownTestSuite() {
    delete a_;
    delete b_;
    delete robot_;
  }

  const Demonstration& demo() const { return a_->data.demos[0].demo; }

  /// Sample i of the demo as a live state of `robot` (rows copied into q_ / v_).
  LiveSample sample(const std::string& robot, std::size_t i) {
    const auto row = static_cast<Eigen::Index>(i);
    q_ = demo().position.row(row).transpose();
    v_ = demo().velocity.row(row).transpose();
    const Pose pose = robot_->forward_kinematics(q_);
    return {robot, sequence_++, demo().time[i],
            {q_.data(), static_cast<std::size_t>(q_.size())},
            {v_.data(), static_cast<std::size_t>(v_.size())},
            {pose[0], pose[1], pose[2], pose[3]}};
  }

  Sessions::Counters::mapped_type count(Sessions& s, const std::string& name) {
    return s.counters()[name];
  }

  static RobotModel* robot_;
  static test::TrainedPolicy *a_, *b_;
  Eigen::VectorXd q_, v_;
  std::uint64_t sequence_ = 1;
};
RobotModel* SessionsTest::robot_ = nullptr;
test::TrainedPolicy* SessionsTest::a_ = nullptr;
test::TrainedPolicy* SessionsTest::b_ = nullptr;

std::vector<TaskObject> reversed(std::vector<TaskObject> objects) {
  std::reverse(objects.begin(), objects.end());
  return objects;
}

TEST_F(SessionsTest, AnswersLikeTheOfflineInstructorOnceThereIsAPolicyAndATask) {
  PolicySwitch policies(*robot_);
  Sessions s(policies, *robot_, {});
  const std::string r1 = "r1";
  auto first = s.answer(sample(r1, 0));
  ASSERT_TRUE(first.has_value());
  EXPECT_EQ(first->status, AnswerStatus::kNoPolicy);
  EXPECT_EQ(first->policy, nullptr);
  ASSERT_TRUE(policies.offer(1, a_->text, "t").activated);
  EXPECT_EQ(s.answer(sample(r1, 0))->status, AnswerStatus::kNoTask);
  // The robot names its objects in another order than the policy: matched by name.
  EXPECT_TRUE(s.configure(r1, 1, reversed(demo().objects)));
  EXPECT_FALSE(s.configure(r1, 1, reversed(demo().objects)));  // the same again: no new episode
  EXPECT_EQ(count(s, "task_configs"), 1u);

  Instructor offline(a_->policy, *robot_, "iso");
  offline.reset(objects_in_policy_order(a_->policy, demo().objects).value());
  for (std::size_t i = 0; i < 20; ++i) {
    const LiveSample live = sample(r1, i);
    const auto got = s.answer(live);
    ASSERT_TRUE(got.has_value());
    ASSERT_EQ(got->status, AnswerStatus::kOk) << i;
    EXPECT_EQ(got->policy->version, 1u);
    EXPECT_EQ(got->source_sequence, live.sequence);
    const Instruction& want = offline.step(live.stamp, q_.data(), v_.data());
    EXPECT_EQ(got->instruction->instructed, want.instructed) << i;
    EXPECT_EQ(got->instruction->confidence, want.confidence) << i;
    EXPECT_EQ(got->instruction->target.distance, want.target.distance) << i;
    EXPECT_EQ(*got->object_names, a_->policy.object_names);
  }
  EXPECT_EQ(count(s, "states_received"), 22u);
  EXPECT_FALSE(s.has_errors());
}

TEST_F(SessionsTest, UnusableTasksAreReportedOncePerPolicyVersion) {
  PolicySwitch policies(*robot_);
  ASSERT_TRUE(policies.offer(1, a_->text, "t").activated);
  Sessions s(policies, *robot_, {});
  const std::string missing = "missing", nan = "nan";
  s.configure(missing, 1, {demo().objects.front()});
  std::vector<TaskObject> bad = demo().objects;
  bad.back().position.y() = std::numeric_limits<double>::quiet_NaN();
  s.configure(nan, 1, bad);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(s.answer(sample(missing, 0))->status, AnswerStatus::kNoTask);
    EXPECT_EQ(s.answer(sample(nan, 0))->status, AnswerStatus::kNoTask);
  }
  EXPECT_EQ(count(s, "tasks_unusable"), 2u);
  const auto errors = s.take_errors();
  ASSERT_EQ(errors.size(), 2u);
  EXPECT_NE(errors[0].find("robot 'missing': task configuration has no object '"),
            std::string::npos)
      << errors[0];
  EXPECT_NE(errors[0].find("that policy version 1 needs"), std::string::npos) << errors[0];
  EXPECT_NE(errors[1].find("has a centre that is not finite or beyond 1e6 m"), std::string::npos)
      << errors[1];
  EXPECT_TRUE(s.take_errors().empty());
  // A NaN centre is never "the same configuration again": each copy is a new one.
  EXPECT_TRUE(s.configure(nan, 1, bad));
  // A new version is a new chance (and a new report); a usable task is served by it.
  ASSERT_TRUE(policies.offer(2, b_->text, "t").activated);
  s.configure(missing, 2, demo().objects);
  const auto served = s.answer(sample(missing, 0));
  EXPECT_EQ(served->status, AnswerStatus::kOk);
  EXPECT_EQ(served->policy->version, 2u);
  EXPECT_EQ(s.answer(sample(nan, 0))->status, AnswerStatus::kNoTask);
  EXPECT_EQ(count(s, "tasks_unusable"), 3u);
}

TEST_F(SessionsTest, MalformedStatesAreAnsweredButNeverReachTheInstructor) {
  PolicySwitch policies(*robot_);
  ASSERT_TRUE(policies.offer(1, a_->text, "t").activated);
  Sessions s(policies, *robot_, {});
  const std::string r1 = "r1";
  s.configure(r1, 1, demo().objects);
  Instructor offline(a_->policy, *robot_, "iso");
  offline.reset(objects_in_policy_order(a_->policy, demo().objects).value());

  LiveSample short_state = sample(r1, 0);
  short_state.velocity = short_state.velocity.first(2);
  EXPECT_EQ(s.answer(short_state)->status, AnswerStatus::kBadState);
  LiveSample nan_state = sample(r1, 0);
  q_[1] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(s.answer(nan_state)->status, AnswerStatus::kBadState);
  LiveSample far = sample(r1, 0);
  far.pose[2] = 1e7;
  EXPECT_EQ(s.answer(far)->status, AnswerStatus::kBadState);
  LiveSample late = sample(r1, 0);
  late.stamp = 1e11;
  EXPECT_EQ(s.answer(late)->status, AnswerStatus::kBadState);
  EXPECT_EQ(count(s, "states_malformed"), 4u);
  const auto errors = s.take_errors();
  ASSERT_EQ(errors.size(), 4u);
  EXPECT_NE(errors[0].find("2 velocities, the robot has 4 joints"), std::string::npos);
  EXPECT_NE(errors[1].find("position 1 not finite"), std::string::npos) << errors[1];
  EXPECT_NE(errors[2].find("end-effector pose"), std::string::npos) << errors[2];
  EXPECT_NE(errors[3].find("stamp not finite or beyond 1e10 s"), std::string::npos);
  // The Instructor saw none of them: the next valid state is its first.
  const LiveSample live = sample(r1, 0);
  const auto got = s.answer(live);
  ASSERT_EQ(got->status, AnswerStatus::kOk);
  EXPECT_EQ(got->instruction->instructed, offline.step(live.stamp, q_.data(), v_.data()).instructed);
}

TEST_F(SessionsTest, StaleOncePerSilenceAndOnlyForServedRobots) {
  PolicySwitch policies(*robot_);
  SessionOptions options;
  options.robot_ids = {"r1"};
  Sessions s(policies, *robot_, options);
  const std::string r1 = "r1", other = "other";
  EXPECT_FALSE(s.answer(sample(other, 0)).has_value());
  EXPECT_FALSE(s.configure(other, 1, demo().objects));
  EXPECT_FALSE(s.silence(other).has_value());
  EXPECT_FALSE(s.silence("").has_value());
  const LiveSample last = sample(r1, 3);
  s.answer(last);
  const auto stale = s.silence(r1);
  ASSERT_TRUE(stale.has_value());
  EXPECT_EQ(stale->status, AnswerStatus::kStale);
  EXPECT_EQ(stale->source_sequence, last.sequence);
  EXPECT_EQ(stale->source_stamp, last.stamp);
  EXPECT_FALSE(s.silence(r1).has_value());  // still silent: no second answer
  s.answer(sample(r1, 4));
  EXPECT_TRUE(s.silence(r1).has_value());
  EXPECT_EQ(count(s, "deadline_missed"), 3u);
  EXPECT_EQ(count(s, "states_received"), 2u);
}

TEST_F(SessionsTest, ValidatorParsesOffTheCallingThreadInOfferOrder) {
  PolicySwitch policies(*robot_);
  std::atomic<int> woken{0};
  PolicyValidator validator(policies, [&] { ++woken; });
  EXPECT_EQ(validator.in_flight(), 0u);
  EXPECT_FALSE(validator.take().has_value());
  validator.offer({1, a_->text, "dds:t", ""});
  validator.offer({2, a_->text.substr(0, 300), "dds:t", ""});
  EXPECT_EQ(validator.in_flight(), 2u);
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (woken < 2 && std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ASSERT_EQ(woken, 2);
  EXPECT_TRUE(validator.ready());
  EXPECT_EQ(policies.active(), nullptr);  // validation installs nothing
  auto first = validator.take();
  ASSERT_TRUE(first.has_value());
  EXPECT_TRUE(first->ok) << first->message;
  EXPECT_EQ(validator.in_flight(), 1u);
  auto second = validator.take();
  ASSERT_TRUE(second.has_value());
  EXPECT_FALSE(second->ok);
  EXPECT_EQ(validator.in_flight(), 0u);
  EXPECT_FALSE(validator.ready());
  EXPECT_TRUE(policies.install(std::move(*first)).activated);
}

}  // namespace
}  // namespace coteach::policy_server
