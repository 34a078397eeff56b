#include "aero/dds/data_sharing.h"

#include <spdlog/spdlog.h>
#include <sys/stat.h>

#include <cstdlib>
#include <fstream>
#include <mutex>

#include "aero/dds/participant.h"

namespace aero::dds {
namespace fs = std::filesystem;

Delivery delivery_from_env() {
  const char* env = std::getenv("AERO_DDS_DELIVERY");
  const std::string v = env == nullptr ? "" : env;
  if (v.empty() || v == "data_sharing") return Delivery::kDataSharing;
  if (v == "transport") return Delivery::kTransport;
  throw DdsError("AERO_DDS_DELIVERY must be data_sharing or transport, got '" + v + "'");
}

std::optional<MemoryIdentity> this_memory(const fs::path& shm_dir, const fs::path& proc_dir) {
  MemoryIdentity m;
  std::ifstream boot(proc_dir / "sys/kernel/random/boot_id");
  if (!std::getline(boot, m.boot_id) || m.boot_id.empty()) return std::nullopt;
  struct stat shm {};
  struct stat net {};
  if (::stat(shm_dir.c_str(), &shm) != 0) return std::nullopt;
  if (::stat((proc_dir / "self/ns/net").c_str(), &net) != 0) return std::nullopt;
  m.shm_device = static_cast<std::uint64_t>(shm.st_dev);
  m.shm_inode = shm.st_ino;
  m.net_namespace = net.st_ino;
  return m;
}

std::uint64_t data_sharing_domain_id(const MemoryIdentity& m) {
  std::uint64_t h = 14695981039346656037ull;  // FNV-1a, 64 bits
  const auto mix = [&h](const void* data, std::size_t n) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < n; ++i) {
      h ^= p[i];
      h *= 1099511628211ull;
    }
  };
  mix(m.boot_id.data(), m.boot_id.size());
  for (const std::uint64_t v : {m.shm_device, m.shm_inode, m.net_namespace}) mix(&v, sizeof v);
  return h;
}

void set_delivery(eprosima::fastdds::dds::DataSharingQosPolicy& policy) {
  // Read once: every endpoint of a process delivers the same way.
  static const std::optional<std::uint64_t> domain = []() -> std::optional<std::uint64_t> {
    if (delivery_from_env() == Delivery::kTransport) return std::nullopt;
    const auto m = this_memory();
    if (!m) {
      spdlog::warn(
          "data sharing off: cannot tell this process's memory (boot id, /dev/shm, "
          "network namespace); the loop goes over the transports");
      return std::nullopt;
    }
    return data_sharing_domain_id(*m);
  }();
  if (!domain) {
    policy.off();
    return;
  }
  policy.automatic();
  policy.add_domain_id(*domain);
}

namespace {
std::mutex& prefixes_mutex() {
  static std::mutex m;
  return m;
}
std::set<std::string>& own_prefixes() {
  static std::set<std::string> s;
  return s;
}
}  // namespace

void register_own_prefix(const std::string& prefix) {
  std::lock_guard<std::mutex> lock(prefixes_mutex());
  own_prefixes().insert(prefix);
}

// fast_datasharing_<12 bytes as 2 hex digits and dots>_<4 bytes in hex and dots>; the last
// byte of the entity id is its kind: 0x02 and 0x03 user writers, 0x04 and 0x07 user readers.
DataSharingUse count_data_sharing(const std::vector<std::string>& segment_names,
                                  const std::set<std::string>& own_prefixes) {
  const std::string head = "fast_datasharing_";
  DataSharingUse use;
  for (const auto& name : std::set<std::string>(segment_names.begin(), segment_names.end())) {
    if (name.rfind(head, 0) != 0) continue;
    const auto sep = name.find('_', head.size());
    if (sep == std::string::npos) continue;
    const std::string prefix = name.substr(head.size(), sep - head.size());
    if (own_prefixes.count(prefix) > 0) continue;
    const auto dot = name.rfind('.');
    if (dot == std::string::npos || dot < sep) continue;
    const unsigned long kind = std::strtoul(name.c_str() + dot + 1, nullptr, 16);
    if (kind == 0x02 || kind == 0x03) ++use.writers_read;
    if (kind == 0x04 || kind == 0x07) ++use.readers_served;
  }
  return use;
}

DataSharingUse data_sharing_use() {
  std::vector<std::string> names;
  std::ifstream maps("/proc/self/maps");
  std::string line;
  while (std::getline(maps, line)) {
    const auto at = line.find("fast_datasharing_");
    if (at == std::string::npos) continue;
    std::string name = line.substr(at);
    const auto end = name.find(' ');  // " (deleted)" after an unlinked one
    if (end != std::string::npos) name.resize(end);
    names.push_back(name);
  }
  std::lock_guard<std::mutex> lock(prefixes_mutex());
  return count_data_sharing(names, own_prefixes());
}

}  // namespace aero::dds
