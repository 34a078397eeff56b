// Who may speak for which controller (common/loop/command_authority.h): a writer is bound to
// the one id its only partition names; a command counts only as its writer's own id.
#include "aero/loop/command_authority.h"

#include <gtest/gtest.h>

namespace aero::loop {
namespace {

TEST(CommandAuthority, PartitionOfAnIdBindsItsWriterToThatId) {
  EXPECT_EQ(command_partition("cascade"), "aero.controller.cascade");
  EXPECT_EQ(bound_controller({command_partition("mrac_fixed")}), "mrac_fixed");
}

TEST(CommandAuthority, NoPartitionSeveralOrAnotherFormBindNothing) {
  EXPECT_FALSE(bound_controller({}));
  EXPECT_FALSE(bound_controller({""}));
  EXPECT_FALSE(bound_controller({"aero.controller."}));
  EXPECT_FALSE(bound_controller({"cascade"}));
  EXPECT_FALSE(bound_controller({"xaero.controller.cascade"}));
  // Two partitions would let one writer speak for two ids.
  EXPECT_FALSE(bound_controller({command_partition("cascade"), command_partition("lqr")}));
}

TEST(CommandAuthority, WildcardsInAPartitionBindNothing) {
  // A writer in "aero.controller.*" matches every reader pattern but is nobody's.
  EXPECT_FALSE(bound_controller({kCommandPartitionPattern}));
  EXPECT_FALSE(bound_controller({"aero.controller.casc?de"}));
  EXPECT_FALSE(bound_controller({"aero.controller.[c]ascade"}));
}

TEST(CommandAuthority, IdsAreShortAndFreeOfPatternCharacters) {
  EXPECT_TRUE(valid_controller_id("mrac_normalized"));
  EXPECT_TRUE(valid_controller_id("lqr-2"));
  EXPECT_FALSE(valid_controller_id(""));
  EXPECT_FALSE(valid_controller_id("a*"));
  EXPECT_FALSE(valid_controller_id("a.b"));
  EXPECT_FALSE(valid_controller_id(std::string(33, 'a')));
  EXPECT_TRUE(valid_controller_id(std::string(32, 'a')));
}

TEST(CommandAuthority, ACommandCountsOnlyAsItsWritersOwnId) {
  EXPECT_EQ(authority(std::string("cascade"), "cascade"), Authority::kOwn);
  EXPECT_EQ(authority(std::string("lqr"), "cascade"), Authority::kImpostor);
  EXPECT_EQ(authority(std::nullopt, "cascade"), Authority::kUnbound);
}

}  // namespace
}  // namespace aero::loop
