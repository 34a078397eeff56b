// Data sharing (dds/data_sharing.h) gives every sample of a writer a slot of the size its type
// announces (TopicDataType::m_typeSize): a type told bounded must fit in it, however full.
#include <fastdds/rtps/common/SerializedPayload.h>
#include <gtest/gtest.h>

#include <string>

#include "aero/dds/topics.h"

namespace aero::dds {
namespace {

template <class Topic, class T>
bool fits_its_slot(T& sample) {
  typename Topic::PubSub type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.m_typeSize);
  if (!type.serialize(&sample, &payload)) return false;
  return payload.length <= type.m_typeSize;
}

const std::string kLongestId(32, 'x');  // ids are at most 32 characters (loop/command_authority.h)

TEST(BoundedTypes, EveryLoopTopicWithoutAKeyIsBounded) {
  EXPECT_TRUE(SensorsTopic::PubSub().is_bounded());
  EXPECT_TRUE(StateTopic::PubSub().is_bounded());
  EXPECT_TRUE(AppliedTopic::PubSub().is_bounded());
}

TEST(BoundedTypes, TheLargestStateFitsItsSlot) {
  msg::State s;
  s.k(~0ull);
  s.estimator_mode(msg::ESTIMATOR_FINITE_DIFFERENCE);
  EXPECT_TRUE(fits_its_slot<StateTopic>(s));
}

TEST(BoundedTypes, TheLargestAppliedFitsItsSlot) {
  msg::Applied a;
  a.controller_id(kLongestId);
  a.mode(msg::PLANT_FAILED);
  EXPECT_TRUE(fits_its_slot<AppliedTopic>(a));
}

TEST(BoundedTypes, ALongerIdCannotBeWrittenIntoTheType) {
  // fixed_string<32> keeps 32 characters: no sample can outgrow the slot through its strings.
  msg::Applied a;
  a.controller_id(std::string(40, 'y'));
  EXPECT_EQ(a.controller_id().size(), 32u);
  EXPECT_TRUE(fits_its_slot<AppliedTopic>(a));
}

TEST(BoundedTypes, TheCommandIsKeyedSoFastDds29DoesNotShareIt) {
  // DataWriterImpl::check_datasharing_compatible (2.9.1): "data type is keyed". Should this
  // change, the command path's delivery changes with it: docs/DESIGN.md says what it costs.
  EXPECT_TRUE(CommandTopic::PubSub().m_isGetKeyDefined);
}

}  // namespace
}  // namespace aero::dds
