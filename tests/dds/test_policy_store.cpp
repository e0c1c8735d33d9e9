// The policy store on disk (coteach/app/policy_store.hpp): new versions never overwrite.
#include <gtest/gtest.h>

#include <filesystem>
#include <unistd.h>

#include "../unit/temp_dir.hpp"
#include "coteach/app/policy_store.hpp"

namespace coteach {
namespace {

TEST(PolicyStore, NewVersionsNeverOverwrite) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("coteach_store_new_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  EXPECT_EQ(app::store_new_version(dir, "a").version, 1u);
  EXPECT_EQ(app::store_new_version(dir, "b").version, 2u);
  EXPECT_EQ(app::store_new_version(dir, "c", 10).version, 10u);
  const auto entries = app::scan_store(dir);
  ASSERT_EQ(entries.size(), 3u);
  EXPECT_EQ(entries[0].path.filename(), "policy-v000001.yaml");
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace coteach
