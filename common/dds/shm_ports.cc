#include "aero/dds/shm_ports.h"

#include <sys/stat.h>
#include <sys/sysmacros.h>

#include <cctype>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

namespace aero::dds {
namespace fs = std::filesystem;

// Fast DDS's name for the segment of a port (its shared-memory domain is "fastrtps").
static std::string port_file_name(std::uint32_t port) {
  return "fastrtps_port" + std::to_string(port);
}

std::uint32_t discovery_port(const eprosima::fastrtps::rtps::PortParameters& ports,
                             std::uint32_t domain, std::uint32_t id) {
  return ports.getUnicastPort(domain, id);
}

std::uint32_t user_port(const eprosima::fastrtps::rtps::PortParameters& ports, std::uint32_t domain,
                        std::uint32_t id) {
  return ports.portBase + ports.domainIDGain * domain + ports.offsetd3 +
         ports.participantIDGain * id;
}

std::optional<std::uint32_t> first_free_participant_id(
    std::uint32_t domain, std::uint32_t candidates,
    const eprosima::fastrtps::rtps::PortParameters& ports,
    const std::function<bool(std::uint32_t port)>& port_taken) {
  for (std::uint32_t id = 0; id < candidates; ++id) {
    if (!port_taken(discovery_port(ports, domain, id)) &&
        !port_taken(user_port(ports, domain, id))) {
      return id;
    }
  }
  return std::nullopt;
}

ShmPortScan::ShmPortScan(fs::path shm_dir, fs::path proc_dir)
    : shm_dir_(std::move(shm_dir)), proc_dir_(std::move(proc_dir)) {}

bool ShmPortScan::taken(std::uint32_t port) {
  struct stat st {};
  if (::stat((shm_dir_ / port_file_name(port)).c_str(), &st) != 0) return false;
  if (!maps_read_) read_maps();
  return mapped_.count({static_cast<std::uint64_t>(st.st_dev), st.st_ino}) > 0;
}

// Each line of /proc/PID/maps: address perms offset major:minor inode path. Processes that
// end while we read, or that we may not read, are skipped: a process we cannot see is one we
// cannot know to avoid (then Fast DDS's own choice stands, as without this scan).
void ShmPortScan::read_maps() {
  maps_read_ = true;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(proc_dir_, ec)) {
    const std::string pid = entry.path().filename().string();
    if (pid.empty() || !std::isdigit(static_cast<unsigned char>(pid[0]))) continue;
    std::ifstream maps(entry.path() / "maps");
    std::string line;
    while (std::getline(maps, line)) {
      if (line.find("fastrtps_port") == std::string::npos) continue;
      std::istringstream in(line);
      std::string address, perms, offset, device;
      std::uint64_t inode = 0;
      if (!(in >> address >> perms >> offset >> device >> inode)) continue;
      unsigned major_id = 0, minor_id = 0;
      if (std::sscanf(device.c_str(), "%x:%x", &major_id, &minor_id) != 2) continue;
      mapped_.insert({static_cast<std::uint64_t>(makedev(major_id, minor_id)), inode});
    }
  }
}

}  // namespace aero::dds
