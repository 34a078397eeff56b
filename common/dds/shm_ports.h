#pragma once
// Which participant id a new process may take without losing what the others send it.
//
// Fast DDS 2.9 gives a new participant the lowest free id, and the id fixes its shared-memory
// ports (files /dev/shm/fastrtps_port<N>). A process killed with -9 leaves its port files
// behind. The next participant that takes its id finds them "zombie" and makes new ones under
// the same names, but every live process that sent to the dead one keeps the old segment
// mapped and pushes into it for as long as it lives: the newcomer never hears them
// (docs/DESIGN.md, "A restarted process"; a restarted controller waited for the setpoint
// schedule forever). So a participant that uses shared memory takes the lowest id whose two
// unicast port files either do not exist or are mapped by no live process.
#include <fastdds/rtps/common/PortParameters.h>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <set>
#include <string>
#include <utility>

namespace aero::dds {

// The RTPS well-known unicast ports of a participant (RTPS 2.2 sec. 9.6.1.1), from the port
// parameters of its QoS: discovery at Fast DDS's getUnicastPort, user data at offset d3.
std::uint32_t discovery_port(const eprosima::fastrtps::rtps::PortParameters& ports,
                             std::uint32_t domain, std::uint32_t id);
std::uint32_t user_port(const eprosima::fastrtps::rtps::PortParameters& ports, std::uint32_t domain,
                        std::uint32_t id);

// The lowest id in [0, candidates) neither of whose unicast ports is taken; nullopt if all are.
std::optional<std::uint32_t> first_free_participant_id(
    std::uint32_t domain, std::uint32_t candidates,
    const eprosima::fastrtps::rtps::PortParameters& ports,
    const std::function<bool(std::uint32_t port)>& port_taken);

// The files (device, inode) some live process maps whose path holds `name_part`, from every
// /proc/PID/maps (by device and inode: the same path names another file in a process with its
// own /dev/shm). Processes that end while we read, or that we may not read, are skipped.
std::set<std::pair<std::uint64_t, std::uint64_t>> mapped_files(
    const std::filesystem::path& proc_dir, const std::string& name_part);

// Removes the data-sharing segments (shm_dir/fast_datasharing_*) that no live process maps
// and that are older than min_age_s: those of writers and readers killed with -9 (a live one
// maps its own segments from their creation; the age keeps a segment being made, not mapped
// yet, from being taken for dead). Returns how many it removed.
int remove_dead_data_sharing_segments(const std::filesystem::path& shm_dir,
                                      const std::filesystem::path& proc_dir, double min_age_s);

// The shared-memory ports as this host has them now: a port is taken when its file exists and
// some live process maps it (that file, by device and inode: the same path names another file
// in a process with its own /dev/shm). The processes are read once, when a file is first found.
class ShmPortScan {
 public:
  explicit ShmPortScan(std::filesystem::path shm_dir = "/dev/shm",
                       std::filesystem::path proc_dir = "/proc");
  bool taken(std::uint32_t port);

 private:
  void read_maps();

  std::filesystem::path shm_dir_;
  std::filesystem::path proc_dir_;
  bool maps_read_ = false;  // only when a port file exists: most starts find none
  std::set<std::pair<std::uint64_t, std::uint64_t>> mapped_;  // (device, inode)
};

}  // namespace aero::dds
