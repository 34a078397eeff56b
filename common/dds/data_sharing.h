#pragma once
// How the loop's samples go from a writer to a reader of another process on this host.
//
// Data sharing (Fast DDS's intra-host delivery): the writer serialises each sample into a
// history it keeps in a shared-memory segment of its own (/dev/shm/fast_datasharing_<guid>),
// and a reader maps that segment and reads the sample where it lies, woken through a
// condition in a segment of its own. No RTPS message, no transport port, no receive thread
// of the participant in between. The transports (shared memory, UDP) are the fall-back.
//
// Fast DDS pairs a writer and a reader this way only when their data-sharing domain ids meet
// (RTPSReader::is_datasharing_compatible_with). Its default id is a hash of the host's MAC
// addresses, which says nothing of the memory: two containers of one host with the host's
// network but their own /dev/shm would pair, the reader fail to open the writer's segment,
// and the pair never match (StatefulReader::matched_writer_add gives up: no fall-back). Ours
// is the identity of what data sharing needs: the same kernel (its boot id), the same
// /dev/shm (the mount's device and inode) and the same network namespace (its inode), so a
// pair across hosts, containers or namespaces falls back to the transports by itself.
//
// Fast DDS 2.9 serves by data sharing only a type it knows to be bounded, keyless, and a
// topic that DDS-Security does not protect (DataWriterImpl::check_datasharing_compatible;
// docs/DESIGN.md, "Data sharing on one host"). AERO_DDS_DELIVERY=transport turns it off (the
// bench compares the two).
#include <cstdint>
#include <fastdds/dds/core/policy/QosPolicies.hpp>
#include <filesystem>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace aero::dds {

enum class Delivery { kDataSharing, kTransport };

// AERO_DDS_DELIVERY: "" or "data_sharing" (the default), "transport". Throws DdsError naming
// the variable on any other value.
Delivery delivery_from_env();

// What data sharing needs two processes to have in common.
struct MemoryIdentity {
  std::string boot_id;           // /proc/sys/kernel/random/boot_id
  std::uint64_t shm_device = 0;  // st_dev and st_ino of the shared-memory directory
  std::uint64_t shm_inode = 0;
  std::uint64_t net_namespace = 0;  // inode of /proc/self/ns/net
};

// This process's, or none when a part cannot be read (then no data sharing: the transports).
std::optional<MemoryIdentity> this_memory(const std::filesystem::path& shm_dir = "/dev/shm",
                                          const std::filesystem::path& proc_dir = "/proc");

// The data-sharing domain id of a memory: equal identities give equal ids, and a part that
// differs gives another (FNV-1a over every part).
std::uint64_t data_sharing_domain_id(const MemoryIdentity& m);

// Data sharing where Fast DDS can serve it (AUTO: else the transports), with this memory's
// domain id; off when AERO_DDS_DELIVERY=transport or the memory cannot be told.
void set_delivery(eprosima::fastdds::dds::DataSharingQosPolicy& policy);

// What this process reads and serves by data sharing now, from the segments it maps
// (/proc/self/maps): a segment named for an endpoint of another participant is a remote
// writer's history (its readers read there) or a remote reader's notification (its writers
// wake it there). Fast DDS names both fast_datasharing_<GUID prefix>_<entity id>.
struct DataSharingUse {
  int writers_read = 0;    // remote writers whose history a reader of this process maps
  int readers_served = 0;  // remote readers a writer of this process notifies
};
// From segment names (the file names in /dev/shm) and this process's GUID prefixes, as Fast
// DDS prints them ("01.0f.2a...").
DataSharingUse count_data_sharing(const std::vector<std::string>& segment_names,
                                  const std::set<std::string>& own_prefixes);
// This process's, its participants' prefixes as registered by dds::Participant.
DataSharingUse data_sharing_use();
void register_own_prefix(const std::string& prefix);

}  // namespace aero::dds
