#include "aero/dds/data_sharing.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <cstdlib>
#include <fstream>

#include "aero/dds/participant.h"
#include "aero/dds/shm_ports.h"

namespace aero::dds {
namespace {
namespace fs = std::filesystem;

MemoryIdentity some_memory() {
  MemoryIdentity m;
  m.boot_id = "0b6e3c1a-5f1e-4a55-9d0c-6f3a0c2b7e11";
  m.shm_device = 23;
  m.shm_inode = 1;
  m.net_namespace = 4026531992u;
  return m;
}

TEST(DataSharingDomain, EqualMemoriesPairAndEachPartThatDiffersSeparates) {
  const MemoryIdentity a = some_memory();
  EXPECT_EQ(data_sharing_domain_id(a), data_sharing_domain_id(some_memory()));
  MemoryIdentity other_host = a;  // another kernel: another boot id
  other_host.boot_id[0] = '1';
  MemoryIdentity own_shm = a;  // a container or a test with its own /dev/shm
  own_shm.shm_device = 24;
  MemoryIdentity other_inode = a;
  other_inode.shm_inode = 2;
  MemoryIdentity other_net = a;  // another network namespace (a container, a test's host)
  other_net.net_namespace += 1;
  for (const auto& m : {other_host, own_shm, other_inode, other_net}) {
    EXPECT_NE(data_sharing_domain_id(a), data_sharing_domain_id(m));
  }
}

TEST(DataSharingDomain, ThisProcessHasOneAndItIsStable) {
  const auto m = this_memory();
  ASSERT_TRUE(m.has_value());  // Linux: boot id, /dev/shm and /proc/self/ns/net are there
  EXPECT_FALSE(m->boot_id.empty());
  const auto again = this_memory();
  ASSERT_TRUE(again.has_value());
  EXPECT_EQ(data_sharing_domain_id(*m), data_sharing_domain_id(*again));
}

TEST(DataSharingDomain, NoneWhenTheMemoryCannotBeTold) {
  EXPECT_FALSE(this_memory("/dev/shm", "/nonexistent-proc").has_value());
  EXPECT_FALSE(this_memory("/nonexistent-shm", "/proc").has_value());
}

TEST(Delivery, DataSharingByDefaultTransportWhenAskedAnythingElseRefused) {
  ::unsetenv("AERO_DDS_DELIVERY");
  EXPECT_EQ(delivery_from_env(), Delivery::kDataSharing);
  ::setenv("AERO_DDS_DELIVERY", "transport", 1);
  EXPECT_EQ(delivery_from_env(), Delivery::kTransport);
  ::setenv("AERO_DDS_DELIVERY", "shm", 1);
  EXPECT_THROW(delivery_from_env(), DdsError);
  ::unsetenv("AERO_DDS_DELIVERY");
}

TEST(CountDataSharing, RemoteWritersAreReadRemoteReadersServedOwnSegmentsNotCounted) {
  const std::string own = "01.0f.aa.bb.01.00.00.00.01.00.00.00";
  const std::string plant = "01.0f.aa.bb.02.00.00.00.00.00.00.00";
  const std::vector<std::string> names = {
      "fast_datasharing_" + own + "_0.0.1.3",    // our writer's history
      "fast_datasharing_" + own + "_0.0.2.4",    // our reader's notification
      "fast_datasharing_" + plant + "_0.0.1.3",  // the plant's sensors writer: read
      "fast_datasharing_" + plant + "_0.0.1.3",  // the same one mapped twice: once
      "fast_datasharing_" + plant + "_0.0.3.2",  // a keyed writer
      "fast_datasharing_" + plant + "_0.0.4.4",  // the plant's reader: served
      "fastrtps_port7411",                       // a transport port: not data sharing
  };
  const DataSharingUse use = count_data_sharing(names, {own});
  EXPECT_EQ(use.writers_read, 2);
  EXPECT_EQ(use.readers_served, 1);
}

class SweepTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("data_sharing_test_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  // Just made: its ctime cannot be set back, so the sweep is asked for an age of 0 instead.
  fs::path segment(const std::string& name) {
    const fs::path p = dir_ / ("fast_datasharing_" + name);
    std::ofstream(p) << std::string(4096, '\0');
    return p;
  }
  fs::path dir_;
};

TEST_F(SweepTest, ASegmentNobodyMapsIsRemovedOneMappedStays) {
  const fs::path dead = segment("01.0f.00.00.dead_0.0.1.3");
  const fs::path live = segment("01.0f.00.00.live_0.0.1.3");
  const fs::path other = dir_ / "fastrtps_port7411";  // not a data-sharing segment
  std::ofstream(other) << "x";
  const int fd = ::open(live.c_str(), O_RDWR);
  void* addr = ::mmap(nullptr, 4096, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
  ASSERT_NE(addr, MAP_FAILED);
  EXPECT_EQ(remove_dead_data_sharing_segments(dir_, "/proc", 0.0), 1);
  EXPECT_FALSE(fs::exists(dead));
  EXPECT_TRUE(fs::exists(live));
  EXPECT_TRUE(fs::exists(other));
  ::munmap(addr, 4096);
  ::close(fd);
}

TEST_F(SweepTest, AYoungSegmentStaysItMayBeBeingMade) {
  const fs::path young = segment("01.0f.00.00.new_0.0.1.3");
  EXPECT_EQ(remove_dead_data_sharing_segments(dir_, "/proc", 60.0), 0);
  EXPECT_TRUE(fs::exists(young));
}

TEST_F(SweepTest, TheSegmentOfAKilledProcessIsRemovedOnceItIsDead) {
  const fs::path file = segment("01.0f.00.00.kill_0.0.1.3");
  int ready[2];
  ASSERT_EQ(::pipe(ready), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    const int fd = ::open(file.c_str(), O_RDWR);
    (void)::mmap(nullptr, 4096, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
    const char c = 'x';
    (void)!::write(ready[1], &c, 1);
    ::pause();
    ::_exit(0);
  }
  char c = 0;
  ASSERT_EQ(::read(ready[0], &c, 1), 1);
  EXPECT_EQ(remove_dead_data_sharing_segments(dir_, "/proc", 0.0), 0);
  EXPECT_TRUE(fs::exists(file));
  ::kill(child, SIGKILL);
  ::waitpid(child, nullptr, 0);
  EXPECT_EQ(remove_dead_data_sharing_segments(dir_, "/proc", 0.0), 1);
  EXPECT_FALSE(fs::exists(file));
  ::close(ready[0]);
  ::close(ready[1]);
}

}  // namespace
}  // namespace aero::dds
