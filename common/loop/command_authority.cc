#include "aero/loop/command_authority.h"

#include <cstring>

namespace aero::loop {

bool valid_controller_id(const std::string& id) {
  if (id.empty() || id.size() > 32) return false;
  for (const char c : id) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '-';
    if (!ok) return false;
  }
  return true;
}

std::string command_partition(const std::string& id) { return kCommandPartitionPrefix + id; }

std::vector<std::string> wire_ids(const std::string& id, bool self_tuning) {
  if (!self_tuning) return {id};
  return {id + "-a", id + "-b"};
}

std::optional<std::string> bound_controller(const std::vector<std::string>& partitions) {
  if (partitions.size() != 1) return std::nullopt;
  const std::string& p = partitions.front();
  const std::size_t n = std::strlen(kCommandPartitionPrefix);
  if (p.compare(0, n, kCommandPartitionPrefix) != 0) return std::nullopt;
  std::string id = p.substr(n);
  if (!valid_controller_id(id)) return std::nullopt;
  return id;
}

}  // namespace aero::loop
