#include "aero/dds/shm_ports.h"

#include <sys/stat.h>
#include <sys/sysmacros.h>

#include <cctype>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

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

void ShmPortScan::read_maps() {
  maps_read_ = true;
  mapped_ = mapped_files(proc_dir_, "fastrtps_port");
}

// Each line of /proc/PID/maps: address perms offset major:minor inode path.
std::set<std::pair<std::uint64_t, std::uint64_t>> mapped_files(const fs::path& proc_dir,
                                                               const std::string& name_part) {
  std::set<std::pair<std::uint64_t, std::uint64_t>> mapped;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(proc_dir, ec)) {
    const std::string pid = entry.path().filename().string();
    if (pid.empty() || !std::isdigit(static_cast<unsigned char>(pid[0]))) continue;
    std::ifstream maps(entry.path() / "maps");
    std::string line;
    while (std::getline(maps, line)) {
      if (line.find(name_part) == std::string::npos) continue;
      std::istringstream in(line);
      std::string address, perms, offset, device;
      std::uint64_t inode = 0;
      if (!(in >> address >> perms >> offset >> device >> inode)) continue;
      unsigned major_id = 0, minor_id = 0;
      if (std::sscanf(device.c_str(), "%x:%x", &major_id, &minor_id) != 2) continue;
      mapped.insert({static_cast<std::uint64_t>(makedev(major_id, minor_id)), inode});
    }
  }
  return mapped;
}

int remove_dead_data_sharing_segments(const fs::path& shm_dir, const fs::path& proc_dir,
                                      double min_age_s) {
  const std::string prefix = "fast_datasharing_";
  std::vector<fs::path> old;
  std::error_code ec;
  const auto now = std::chrono::system_clock::now();
  for (const auto& entry : fs::directory_iterator(shm_dir, ec)) {
    if (entry.path().filename().string().rfind(prefix, 0) != 0) continue;
    struct stat st {};
    if (::stat(entry.path().c_str(), &st) != 0) continue;
    const auto changed = std::chrono::system_clock::from_time_t(st.st_ctime);
    if (std::chrono::duration<double>(now - changed).count() >= min_age_s) {
      old.push_back(entry.path());
    }
  }
  if (old.empty()) return 0;
  const auto mapped = mapped_files(proc_dir, prefix);
  int removed = 0;
  for (const auto& p : old) {
    struct stat st {};
    if (::stat(p.c_str(), &st) != 0) continue;
    if (mapped.count({static_cast<std::uint64_t>(st.st_dev), st.st_ino}) > 0) continue;
    if (fs::remove(p, ec)) ++removed;
  }
  return removed;
}

}  // namespace aero::dds
