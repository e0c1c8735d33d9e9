// The segmenter's DatasetCollector: what it holds of a dataset between messages.
#include <gtest/gtest.h>

#include "collector_fixtures.hpp"
#include "dataset_collector.hpp"

namespace coteach {
namespace {

using Dataset = test::CollectorDataset;

TEST(DatasetCollector, HoldsTheCurrentRevisionsDemosInAnnouncementOrder) {
  const Dataset data;
  segmenter::DatasetCollector c;
  EXPECT_TRUE(c.announce(data.announcement(1)));
  EXPECT_FALSE(c.announce(data.announcement(1))) << "the same revision again changes nothing";
  EXPECT_EQ(c.missing(), (std::vector<std::string>{"d0", "d1"}));
  std::string why;
  EXPECT_FALSE(c.add(data.assembled(1), 2, &why));
  EXPECT_NE(why.find("revision 2, current 1"), std::string::npos) << why;
  wire::AssembledDemo cut = data.assembled(0);
  cut.demo.time.pop_back();
  cut.demo.position.conservativeResize(cut.demo.position.rows() - 1, Eigen::NoChange);
  EXPECT_FALSE(c.add(cut, 1, &why)) << "a demo shorter than announced";
  EXPECT_TRUE(c.add(data.assembled(1), 1, &why)) << why;
  EXPECT_FALSE(c.complete());
  EXPECT_EQ(c.missing(), (std::vector<std::string>{"d0"}));
  EXPECT_TRUE(c.add(data.assembled(0), 1, &why)) << why;
  ASSERT_TRUE(c.complete());
  const std::vector<Demonstration> out = c.take_demos();
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[0].name, "d0");
  EXPECT_EQ(out[1].name, "d1");
  // A newer revision drops what was held.
  EXPECT_TRUE(c.announce(data.announcement(2, 1)));
  EXPECT_EQ(c.missing(), (std::vector<std::string>{"d0"}));
  // A description that does not match its hash is refused.
  msg::DatasetAnnouncement bad = data.announcement(3);
  bad.robot_hash(std::string(64, '0'));
  EXPECT_THROW(c.announce(bad), std::invalid_argument);
}

}  // namespace
}  // namespace coteach
