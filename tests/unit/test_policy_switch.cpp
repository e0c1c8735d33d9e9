// Hot-swap rules of the policy server, without DDS.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <future>
#include <unistd.h>

#include "coteach/io/atomic_file.hpp"
#include "policy_fixtures.hpp"
#include "policy_switch.hpp"

namespace coteach::policy_server {
namespace {

class PolicySwitchTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    robot_ = new RobotModel(sim::default_excavator());
    a_ = new test::TrainedPolicy(test::train_test_policy(*robot_, 11));
    b_ = new test::TrainedPolicy(test::train_test_policy(*robot_, 12));
    c_ = new test::TrainedPolicy(test::train_test_policy(*robot_, 13));
  }
  static void TearDownTestSuite() {
    delete a_;
    delete b_;
    delete c_;
    delete robot_;
  }
  static RobotModel* robot_;
  static test::TrainedPolicy *a_, *b_, *c_;
};
RobotModel* PolicySwitchTest::robot_ = nullptr;
test::TrainedPolicy* PolicySwitchTest::a_ = nullptr;
test::TrainedPolicy* PolicySwitchTest::b_ = nullptr;
test::TrainedPolicy* PolicySwitchTest::c_ = nullptr;

// What the server does: validate on another thread while the switch keeps serving, install
// between two samples. The active version changes only at install().
TEST_F(PolicySwitchTest, ValidationOffTheServingThreadThenInstall) {
  PolicySwitch s(*robot_);
  ASSERT_TRUE(s.offer(1, a_->text, "t").activated);
  auto pending = std::async(std::launch::async, [&] { return s.validate(2, b_->text, "t", ""); });
  auto bad = std::async(std::launch::async,
                        [&] { return s.validate(3, a_->text.substr(0, 500), "t", ""); });
  ValidatedVersion v2 = pending.get();
  ValidatedVersion v3 = bad.get();
  EXPECT_EQ(s.active()->version, 1u);  // validation alone swaps nothing
  ASSERT_TRUE(v2.ok) << v2.message;
  EXPECT_FALSE(v3.ok);
  const SwitchResult r3 = s.install(std::move(v3));
  EXPECT_FALSE(r3.ok);
  EXPECT_NE(r3.message.find("version 3"), std::string::npos) << r3.message;
  EXPECT_TRUE(s.install(std::move(v2)).activated);
  EXPECT_EQ(s.active()->version, 2u);
  // A version validated before another with the same number was installed is still refused.
  ValidatedVersion again = s.validate(2, c_->text, "t", "");
  ASSERT_TRUE(again.ok);
  EXPECT_FALSE(s.install(std::move(again)).ok);
  EXPECT_EQ(s.active()->policy->subgoal_count(), b_->policy.subgoal_count());
}

TEST_F(PolicySwitchTest, NewerValidVersionBecomesActive) {
  PolicySwitch s(*robot_);
  EXPECT_EQ(s.active(), nullptr);
  EXPECT_TRUE(s.offer(1, a_->text, "t").activated);
  ASSERT_NE(s.active(), nullptr);
  EXPECT_EQ(s.active()->version, 1u);
  const auto g = s.generation();
  const SwitchResult r = s.offer(2, b_->text, "t");
  EXPECT_TRUE(r.ok && r.activated) << r.message;
  EXPECT_EQ(s.active()->version, 2u);
  EXPECT_EQ(s.generation(), g + 1);
  EXPECT_EQ(s.active()->policy->subgoal_count(), b_->policy.subgoal_count());
}

TEST_F(PolicySwitchTest, BadVersionIsRejectedAndOldKeepsServing) {
  PolicySwitch s(*robot_);
  ASSERT_TRUE(s.offer(1, a_->text, "t").ok);
  std::string corrupt = b_->text;
  corrupt[corrupt.size() / 2] = corrupt[corrupt.size() / 2] == '1' ? '2' : '1';
  const SwitchResult r = s.offer(2, corrupt, "t");
  EXPECT_FALSE(r.ok);
  EXPECT_FALSE(r.message.empty());
  EXPECT_EQ(s.active()->version, 1u);
  EXPECT_FALSE(s.offer(3, "not: a policy\n", "t").ok);
  EXPECT_FALSE(s.offer(0, b_->text, "t").ok);
  EXPECT_FALSE(s.offer(4, b_->text, "t", std::string(64, 'a')).ok);  // announced hash differs
  EXPECT_EQ(s.active()->version, 1u);
}

TEST_F(PolicySwitchTest, PolicyForAnotherRobotIsRejected) {
  RobotModel other = sim::default_excavator();
  other.joints[1].max_velocity = 0.7;  // another robot description: another robot hash
  const auto foreign = test::train_test_policy(other, 11);
  PolicySwitch s(*robot_);
  EXPECT_FALSE(s.offer(1, foreign.text, "t").ok);
  EXPECT_EQ(s.active(), nullptr);
}

TEST_F(PolicySwitchTest, VersionReuseWithOtherContentIsRejected) {
  PolicySwitch s(*robot_);
  ASSERT_TRUE(s.offer(1, a_->text, "t").ok);
  EXPECT_FALSE(s.offer(1, b_->text, "t").ok);
  const SwitchResult again = s.offer(1, a_->text, "t");
  EXPECT_TRUE(again.ok);
  EXPECT_FALSE(again.activated);
}

TEST_F(PolicySwitchTest, OlderVersionIsKeptNotActivated) {
  PolicySwitch s(*robot_);
  ASSERT_TRUE(s.offer(5, b_->text, "t").ok);
  const SwitchResult r = s.offer(3, a_->text, "t");
  EXPECT_TRUE(r.ok);
  EXPECT_FALSE(r.activated);
  EXPECT_EQ(s.active()->version, 5u);
  EXPECT_EQ(s.versions(), (std::vector<std::uint64_t>{3, 5}));
}

TEST_F(PolicySwitchTest, PinRollbackUnpin) {
  PolicySwitch s(*robot_);
  ASSERT_TRUE(s.offer(1, a_->text, "t").ok);
  ASSERT_TRUE(s.offer(2, b_->text, "t").ok);
  EXPECT_FALSE(s.pin(7).ok);
  EXPECT_TRUE(s.pin(1).activated);
  EXPECT_TRUE(s.pinned());
  const SwitchResult newer = s.offer(3, c_->text, "t");
  EXPECT_TRUE(newer.ok);
  EXPECT_FALSE(newer.activated);  // pinned
  EXPECT_EQ(s.active()->version, 1u);
  EXPECT_TRUE(s.unpin().activated);
  EXPECT_EQ(s.active()->version, 3u);
  const SwitchResult back = s.rollback();
  EXPECT_TRUE(back.ok) << back.message;
  EXPECT_EQ(s.active()->version, 2u);
  EXPECT_TRUE(s.pinned());
  EXPECT_TRUE(s.rollback().ok);
  EXPECT_EQ(s.active()->version, 1u);
  EXPECT_FALSE(s.rollback().ok);  // nothing older
  EXPECT_EQ(s.active()->version, 1u);
}

TEST_F(PolicySwitchTest, KeepsBoundedHistoryButNeverDropsActive) {
  PolicySwitch s(*robot_, 2);
  ASSERT_TRUE(s.offer(1, a_->text, "t").ok);
  ASSERT_TRUE(s.pin(1).ok);
  ASSERT_TRUE(s.offer(2, b_->text, "t").ok);
  ASSERT_TRUE(s.offer(3, c_->text, "t").ok);
  EXPECT_EQ(s.versions(), (std::vector<std::uint64_t>{1, 3}));
  EXPECT_EQ(s.active()->version, 1u);
}

TEST_F(PolicySwitchTest, StoreScanPicksNewestValidVersion) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("coteach_store_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  io::write_file_new(dir / store_file_name(1), a_->text);
  io::write_file_new(dir / store_file_name(2), b_->text);
  io::write_file_new(dir / store_file_name(3), "corrupt\n");
  io::write_file_new(dir / "notes.txt", "ignored");
  EXPECT_EQ(store_file_name(42), "policy-v000042.yaml");
  const auto entries = scan_store(dir);
  ASSERT_EQ(entries.size(), 3u);
  EXPECT_EQ(entries.back().version, 3u);
  PolicySwitch s(*robot_);
  const auto messages = load_newest_from_store(s, dir);
  EXPECT_EQ(messages.size(), 2u);  // 3 rejected, 2 accepted
  ASSERT_NE(s.active(), nullptr);
  EXPECT_EQ(s.active()->version, 2u);
  // A version the trainer's publish gate held back is skipped: 3 rejected, 2 skipped, 1 served.
  app::mark_held_back(entries[1], "version 2 held back: completion 0.1 < 0.9");
  EXPECT_TRUE(app::is_held_back(entries[1]));
  EXPECT_EQ(scan_store(dir).size(), 3u);  // the marker is not a version
  PolicySwitch t(*robot_);
  const auto skipped = load_newest_from_store(t, dir);
  ASSERT_EQ(skipped.size(), 3u);
  EXPECT_NE(skipped[1].find("held back"), std::string::npos) << skipped[1];
  ASSERT_NE(t.active(), nullptr);
  EXPECT_EQ(t.active()->version, 1u);
  EXPECT_TRUE(scan_store(dir / "missing").empty());
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace coteach::policy_server
