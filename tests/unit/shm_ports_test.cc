#include "aero/dds/shm_ports.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/mman.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <fstream>
#include <set>

namespace aero::dds {
namespace {
namespace fs = std::filesystem;

using eprosima::fastrtps::rtps::PortParameters;

TEST(UnicastPorts, AreTheRtpsWellKnownOnesWithFastDdsDefaults) {
  const PortParameters ports;
  EXPECT_EQ(discovery_port(ports, 0, 0), 7410u);
  EXPECT_EQ(user_port(ports, 0, 0), 7411u);
  // Domain 7, participant 1: the user port a restarted controller reset in the stuck run.
  EXPECT_EQ(discovery_port(ports, 7, 1), 9162u);
  EXPECT_EQ(user_port(ports, 7, 1), 9163u);
}

TEST(FirstFreeParticipantId, SkipsAnIdWithEitherPortTaken) {
  const PortParameters ports;
  const std::set<std::uint32_t> taken = {discovery_port(ports, 3, 0), user_port(ports, 3, 1)};
  const auto id =
      first_free_participant_id(3, 24, ports, [&](std::uint32_t p) { return taken.count(p) > 0; });
  ASSERT_TRUE(id.has_value());
  EXPECT_EQ(*id, 2u);
}

TEST(FirstFreeParticipantId, NoneWhenEveryCandidateIsTaken) {
  EXPECT_FALSE(
      first_free_participant_id(0, 4, PortParameters{}, [](std::uint32_t) { return true; }));
}

class ShmPortScanTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("shm_ports_test_" + std::to_string(::getpid()));
    fs::create_directories(dir_ / "a");
    fs::create_directories(dir_ / "b");
  }
  void TearDown() override { fs::remove_all(dir_); }

  fs::path make_port_file(const fs::path& sub, std::uint32_t port) {
    const fs::path p = dir_ / sub / ("fastrtps_port" + std::to_string(port));
    std::ofstream(p) << std::string(4096, '\0');
    return p;
  }

  // Maps the file as a Fast DDS port owner or sender does; unmapped and closed at the end.
  struct Mapping {
    explicit Mapping(const fs::path& p) {
      fd = ::open(p.c_str(), O_RDWR);
      addr = ::mmap(nullptr, 4096, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
    }
    ~Mapping() {
      ::munmap(addr, 4096);
      ::close(fd);
    }
    int fd = -1;
    void* addr = nullptr;
  };

  fs::path dir_;
};

TEST_F(ShmPortScanTest, AFileNobodyMapsIsFree) {
  make_port_file("a", 7411);
  ShmPortScan scan(dir_ / "a");
  EXPECT_FALSE(scan.taken(7411));  // what a killed process leaves once no one else maps it
  EXPECT_FALSE(scan.taken(7413));  // no file at all
}

TEST_F(ShmPortScanTest, AFileALiveProcessMapsIsTaken) {
  const Mapping m(make_port_file("a", 7411));
  ASSERT_NE(m.addr, MAP_FAILED);
  ShmPortScan scan(dir_ / "a");
  EXPECT_TRUE(scan.taken(7411));
}

TEST_F(ShmPortScanTest, TheSameNameInAnotherDirectoryIsAnotherFile) {
  // A process with its own /dev/shm maps a file of the same name: not ours.
  const Mapping m(make_port_file("a", 7411));
  make_port_file("b", 7411);
  ShmPortScan scan(dir_ / "b");
  EXPECT_FALSE(scan.taken(7411));
}

TEST_F(ShmPortScanTest, APortIsFreedWhenTheLastProcessMappingItIsKilled) {
  const fs::path file = make_port_file("a", 7415);
  int ready[2];
  ASSERT_EQ(::pipe(ready), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    const Mapping m(file);
    const char c = 'x';
    (void)!::write(ready[1], &c, 1);
    ::pause();
    ::_exit(0);
  }
  char c = 0;
  ASSERT_EQ(::read(ready[0], &c, 1), 1);
  EXPECT_TRUE(ShmPortScan(dir_ / "a").taken(7415));
  ::kill(child, SIGKILL);
  ::waitpid(child, nullptr, 0);
  EXPECT_FALSE(ShmPortScan(dir_ / "a").taken(7415));
  ::close(ready[0]);
  ::close(ready[1]);
}

}  // namespace
}  // namespace aero::dds
