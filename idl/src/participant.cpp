// The Fast DDS side of xvert::dds (participant.hpp). Entity creation follows
// the Fast DDS 2.x examples: participant -> register type -> topic ->
// publisher/subscriber -> writer/reader, each checked; teardown is
// delete_contained_entities then delete_participant.
#include "xvert/dds/participant.hpp"

#include <algorithm>
#include <charconv>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <functional>
#include <map>
#include <mutex>
#include <new>
#include <system_error>

#include <fastdds/dds/core/condition/GuardCondition.hpp>
#include <fastdds/dds/core/condition/StatusCondition.hpp>
#include <fastdds/dds/core/condition/WaitSet.hpp>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastdds/rtps/attributes/ServerAttributes.h>
#include <fastdds/rtps/builtin/data/ParticipantProxyData.h>
#include <fastdds/rtps/builtin/data/ReaderProxyData.h>
#include <fastdds/rtps/builtin/data/WriterProxyData.h>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>

namespace xvert::dds {

namespace fdds = eprosima::fastdds::dds;
namespace frtps = eprosima::fastrtps::rtps;
namespace ftransport = eprosima::fastdds::rtps;
using Duration = eprosima::fastrtps::Duration_t;
using ReturnCode_t = eprosima::fastrtps::types::ReturnCode_t;

namespace {

// Profile names in config/dds/xvert_qos.xml.
constexpr const char* kParticipantProfile = "xvert_participant";
constexpr const char* kPeriodicProfile = "periodic";
constexpr const char* kStatsProfile = "stats";

// Write() on a best-effort writer never waits for readers; this bounds its
// wait for the writer's own history lock, well under the 5 ms period.
constexpr std::int32_t kPeriodicMaxBlockingNs = 1'000'000;
// Payloads a periodic writer keeps beyond its history of 1. With data
// sharing a reader takes samples straight from the writer's pool, so a reader
// delayed by more than the pool (default: 1 + 1 samples, 5 ms at 200 Hz)
// loses them, however deep its own history: 100 extra is 0.5 s at 200 Hz.
constexpr std::int32_t kPeriodicExtraSamples = 100;
// A KEEP_LAST reliable writer never waits for acknowledgements either; this
// bounds the lock wait of a 1 Hz statistics write.
constexpr std::int32_t kStatsMaxBlockingNs = 10'000'000;

// DDS domain ids map onto UDP ports 7400 + 250 * domain + ...; 232 is the last
// domain whose ports stay below 65536.
constexpr int kMaxDomainId = 232;

void SetError(std::string* error, std::string message) {
  if (error) *error = std::move(message);
}

std::size_t QosIndex(Qos q) { return q == Qos::kPeriodic ? 0 : (q == Qos::kStats ? 1 : 2); }

const char* ProfileName(Qos q) { return q == Qos::kPeriodic ? kPeriodicProfile : kStatsProfile; }

// The built-in equivalents of xvert_qos.xml: keep the two in step
// (tests/dds/participant_test.cc checks the file's values against these and
// runs its behaviour tests with both).
fdds::DomainParticipantQos BuiltinParticipantQos() {
  fdds::DomainParticipantQos q = fdds::PARTICIPANT_QOS_DEFAULT;
  auto& discovery = q.wire_protocol().builtin.discovery_config;
  // A vanished process is dropped after 10 s; announced every 2 s.
  discovery.leaseDuration = Duration(10, 0);
  discovery.leaseDuration_announcementperiod = Duration(2, 0);
  // Five announcements 100 ms apart at start-up: fast discovery on a rig.
  discovery.initial_announcements.count = 5;
  discovery.initial_announcements.period = Duration(0, 100'000'000);
  return q;
}

fdds::DataWriterQos BuiltinWriterQos(Qos kind) {
  fdds::DataWriterQos q = fdds::DATAWRITER_QOS_DEFAULT;
  q.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
  q.history().depth = 1;
  q.publish_mode().kind = fdds::SYNCHRONOUS_PUBLISH_MODE;
  if (kind == Qos::kPeriodic) {
    q.reliability().kind = fdds::BEST_EFFORT_RELIABILITY_QOS;
    q.reliability().max_blocking_time = Duration(0, kPeriodicMaxBlockingNs);
    q.durability().kind = fdds::VOLATILE_DURABILITY_QOS;
    q.endpoint().history_memory_policy = frtps::PREALLOCATED_MEMORY_MODE;
    q.resource_limits().extra_samples = kPeriodicExtraSamples;
  } else {
    q.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
    q.reliability().max_blocking_time = Duration(0, kStatsMaxBlockingNs);
    q.durability().kind = fdds::TRANSIENT_LOCAL_DURABILITY_QOS;
    q.endpoint().history_memory_policy = frtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE;
  }
  return q;
}

fdds::DataReaderQos BuiltinReaderQos(Qos kind) {
  fdds::DataReaderQos q = fdds::DATAREADER_QOS_DEFAULT;
  q.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
  q.history().depth = 1;
  if (kind == Qos::kPeriodic) {
    q.reliability().kind = fdds::BEST_EFFORT_RELIABILITY_QOS;
    q.durability().kind = fdds::VOLATILE_DURABILITY_QOS;
    q.endpoint().history_memory_policy = frtps::PREALLOCATED_MEMORY_MODE;
  } else {
    q.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
    q.durability().kind = fdds::TRANSIENT_LOCAL_DURABILITY_QOS;
    q.endpoint().history_memory_policy = frtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE;
  }
  return q;
}

// "ip" or "ip:port" -> a UDPv4 locator. Port 0 (none given) makes Fast DDS
// try the well-known ports of participant indices 0 to maxInitialPeersRange-1.
bool ParsePeer(const std::string& text, frtps::Locator_t* loc, std::string* error) {
  std::string ip = text;
  std::uint32_t port = 0;
  if (const auto colon = text.rfind(':'); colon != std::string::npos) {
    ip = text.substr(0, colon);
    const char* first = text.data() + colon + 1;
    const char* last = text.data() + text.size();
    const auto [end, ec] = std::from_chars(first, last, port);
    if (ec != std::errc() || end != last || port == 0 || port > 65535) {
      SetError(error, "initial peer '" + text + "': port must be an integer in [1, 65535]");
      return false;
    }
  }
  *loc = frtps::Locator_t(LOCATOR_KIND_UDPv4, port);
  if (!frtps::IPLocator::isIPv4(ip) || !frtps::IPLocator::setIPv4(*loc, ip)) {
    SetError(error, "initial peer '" + text + "': expected an IPv4 address, \"ip\" or \"ip:port\"");
    return false;
  }
  return true;
}

constexpr std::uint32_t kUdpReceiveBufferBytes = 4u << 20;

// min(net.core.rmem_max, kUdpReceiveBufferBytes); 0 (the socket's default)
// when the ceiling cannot be read or is below 208 KiB.
std::uint32_t UdpReceiveBufferBytes() {
  std::FILE* f = std::fopen("/proc/sys/net/core/rmem_max", "r");
  if (!f) return 0;
  unsigned long max = 0;
  const bool ok = std::fscanf(f, "%lu", &max) == 1;
  std::fclose(f);
  if (!ok || max < 212992) return 0;
  return static_cast<std::uint32_t>(std::min<unsigned long>(max, kUdpReceiveBufferBytes));
}

// Transports come from DdsConfig, whatever the participant profile says:
// the netns tests switch them per process.
bool ConfigureTransports(const DdsConfig& c, fdds::DomainParticipantQos* q, std::string* error) {
  auto& t = q->transport();
  t.use_builtin_transports = false;
  t.user_transports.clear();
  if (c.shared_memory) t.user_transports.push_back(std::make_shared<ftransport::SharedMemTransportDescriptor>());
  auto udp = std::make_shared<ftransport::UDPv4TransportDescriptor>();
  // A full socket buffer drops the datagram instead of blocking the writing
  // thread: right for best-effort streams; reliable ones repeat it.
  udp->non_blocking_send = true;
  // The receive buffer at the host's ceiling (net.core.rmem_max), up to
  // kUdpReceiveBufferBytes, rather than rmem_default (208 KiB): when a
  // rig's processes start at once, their discovery and DDS Security
  // handshake messages (certificates, a few KiB each) come in bursts that
  // overflowed default buffers (the kernel's UDP RcvbufErrors: up to 73
  // datagrams at the start of three rigs and two monitors; none with
  // this). A lost message is repeated only after a period (a handshake's
  // every 500 ms, an announcement's every few seconds): a slower start.
  udp->receiveBufferSize = UdpReceiveBufferBytes();
  t.user_transports.push_back(udp);

  auto& peers = q->wire_protocol().builtin.initialPeersList;
  for (const std::string& p : c.initial_peers) {
    frtps::Locator_t loc;
    if (!ParsePeer(p, &loc, error)) return false;
    peers.push_back(loc);
  }
  return true;
}

}  // namespace

namespace detail {

// Keeps DdsConfig::track_discovery's list, from the participant listener's
// discovery callbacks (Fast DDS's own threads). Only discovery callbacks are
// taken (status mask none), so no reader's or writer's status is stolen.
class DiscoveryListener final : public fdds::DomainParticipantListener {
 public:
  DiscoveryListener() = default;

  void on_participant_discovery(fdds::DomainParticipant* self, frtps::ParticipantDiscoveryInfo&& info) override {
    if (self && info.info.m_guid.guidPrefix == self->guid().guidPrefix) return;
    const std::string key = Hex(info.info.m_guid.guidPrefix);
    std::lock_guard<std::mutex> lock(mutex_);
    switch (info.status) {
      case frtps::ParticipantDiscoveryInfo::DISCOVERED_PARTICIPANT:
      case frtps::ParticipantDiscoveryInfo::CHANGED_QOS_PARTICIPANT: {
        Remote& r = participants_[key];
        r.name = info.info.m_participantName.to_string();
        const auto& bytes = info.info.m_userData.data_vec();
        r.rig = RigNameFromUserData(std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
        break;
      }
      case frtps::ParticipantDiscoveryInfo::REMOVED_PARTICIPANT:
      case frtps::ParticipantDiscoveryInfo::DROPPED_PARTICIPANT:
        participants_.erase(key);
        break;
    }
  }
  void on_publisher_discovery(fdds::DomainParticipant* self, frtps::WriterDiscoveryInfo&& info) override {
    if (self && info.info.guid().guidPrefix == self->guid().guidPrefix) return;
    OnEndpoint(info.info.guid(), info.info.topicName().to_string(), info.info.m_qos.m_partition.names(), true,
               info.status == frtps::WriterDiscoveryInfo::REMOVED_WRITER);
  }
  void on_subscriber_discovery(fdds::DomainParticipant* self, frtps::ReaderDiscoveryInfo&& info) override {
    if (self && info.info.guid().guidPrefix == self->guid().guidPrefix) return;
    OnEndpoint(info.info.guid(), info.info.topicName().to_string(), info.info.m_qos.m_partition.names(), false,
               info.status == frtps::ReaderDiscoveryInfo::REMOVED_READER);
  }

  // The owner of endpoint `guid` if that endpoint names `partition` itself
  // (a wildcard pattern that DDS matches to it does not count).
  std::optional<DiscoveredParticipant> Owner(const frtps::GUID_t& guid, std::string_view partition) const {
    const std::string key = Hex(guid.guidPrefix);
    const std::string id = EntityHex(guid.entityId);
    std::lock_guard<std::mutex> lock(mutex_);
    const auto p = participants_.find(key);
    if (p == participants_.end()) return std::nullopt;
    const auto e = p->second.endpoints.find(id);
    if (e == p->second.endpoints.end() || !In(e->second.partitions, partition)) return std::nullopt;
    return DiscoveredParticipant{p->second.name, key, p->second.rig, {}, {}};
  }

  // The participants with endpoints in `partition`, and those endpoints.
  std::vector<DiscoveredParticipant> Snapshot(std::string_view partition) const {
    std::vector<DiscoveredParticipant> out;
    std::lock_guard<std::mutex> lock(mutex_);
    for (const auto& [prefix, p] : participants_) {
      DiscoveredParticipant d{p.name, prefix, p.rig, {}, {}};
      for (const auto& [guid, e] : p.endpoints)
        if (In(e.partitions, partition)) (e.writer ? d.writes : d.reads).push_back(e.topic);
      if (d.writes.empty() && d.reads.empty()) continue;  // another rig's, or not yet announced
      for (auto* v : {&d.writes, &d.reads}) {
        std::sort(v->begin(), v->end());
        v->erase(std::unique(v->begin(), v->end()), v->end());
      }
      out.push_back(std::move(d));
    }
    std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) {
      return a.name != b.name ? a.name < b.name : a.guid_prefix < b.guid_prefix;
    });
    return out;
  }

  std::vector<std::string> Partitions() const {
    std::vector<std::string> out;
    std::lock_guard<std::mutex> lock(mutex_);
    for (const auto& [prefix, p] : participants_)
      for (const auto& [guid, e] : p.endpoints) out.insert(out.end(), e.partitions.begin(), e.partitions.end());
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
    return out;
  }

 private:
  struct Endpoint {
    std::string topic;
    std::vector<std::string> partitions;  // as announced; empty: the default partition
    bool writer = false;
  };
  struct Remote {
    std::string name;
    std::string rig;
    std::map<std::string, Endpoint> endpoints;  // by entity id
  };

  static std::string EntityHex(const frtps::EntityId_t& e) {
    char id[16];
    std::snprintf(id, sizeof id, "%02x%02x%02x%02x", e.value[0], e.value[1], e.value[2], e.value[3]);
    return id;
  }

  // An endpoint with no partition is in the default one, "".
  static bool In(const std::vector<std::string>& partitions, std::string_view partition) {
    if (partitions.empty()) return partition.empty();
    return std::find(partitions.begin(), partitions.end(), partition) != partitions.end();
  }

 public:
  static std::string Hex(const frtps::GuidPrefix_t& p) {
    static constexpr char kDigits[] = "0123456789abcdef";
    std::string s;
    for (const auto b : p.value) {
      s += kDigits[(b >> 4) & 0xF];
      s += kDigits[b & 0xF];
    }
    return s;
  }

 private:
  void OnEndpoint(const frtps::GUID_t& guid, std::string topic, const std::vector<std::string>& partitions,
                  bool writer, bool removed) {
    const std::string key = Hex(guid.guidPrefix);
    const std::string id = EntityHex(guid.entityId);
    std::lock_guard<std::mutex> lock(mutex_);
    Remote& r = participants_[key];  // an endpoint may be reported before its participant's name
    if (removed) {
      r.endpoints.erase(id);
    } else {
      r.endpoints[id] = {std::move(topic), partitions, writer};
    }
  }

  mutable std::mutex mutex_;
  std::map<std::string, Remote> participants_;  // by GUID prefix
};

struct ParticipantImpl {
  DdsConfig config;
  fdds::DomainParticipant* participant = nullptr;
  fdds::Publisher* publisher = nullptr;
  fdds::Subscriber* subscriber = nullptr;
  fdds::DataWriterQos writer_qos[3];
  fdds::DataReaderQos reader_qos[3];
  // Outlives `participant` (deleted in the destructor's body, before members).
  std::unique_ptr<DiscoveryListener> discovery;

  std::mutex mutex;  // guards topics, other_subscribers and entity creation
  std::map<std::string, fdds::Topic*, std::less<>> topics;
  // Subscribers in partitions other than config.partition (MakeReader's
  // `partition`), made on first use.
  std::map<std::string, fdds::Subscriber*, std::less<>> other_subscribers;

  // The subscriber of `partition` ("" or config.partition: the main one).
  // Caller holds mutex.
  fdds::Subscriber* SubscriberFor(std::string_view partition, std::string* error) {
    if (partition.empty() || partition == config.partition) return subscriber;
    if (const auto it = other_subscribers.find(partition); it != other_subscribers.end()) return it->second;
    if (const std::string why = PartitionError(partition); !why.empty()) {
      SetError(error, why);
      return nullptr;
    }
    fdds::SubscriberQos q = fdds::SUBSCRIBER_QOS_DEFAULT;
    q.partition().push_back(std::string(partition).c_str());
    fdds::Subscriber* s = participant->create_subscriber(q);
    if (!s) {
      SetError(error, "cannot create a DDS subscriber in partition '" + std::string(partition) + "'");
      return nullptr;
    }
    other_subscribers.emplace(std::string(partition), s);
    return s;
  }

  ParticipantImpl() = default;
  ParticipantImpl(const ParticipantImpl&) = delete;
  ParticipantImpl& operator=(const ParticipantImpl&) = delete;
  ~ParticipantImpl() {
    if (!participant) return;
    // Writers and readers still alive hold a reference to this object, so
    // by now only the publisher, subscriber and topics remain.
    participant->delete_contained_entities();
    fdds::DomainParticipantFactory::get_instance()->delete_participant(participant);
  }

  // The topic `name` of the type factory makes, registering the type and
  // creating the topic on first use. Caller holds mutex.
  fdds::Topic* GetTopic(std::string_view name, TypeFactory factory, std::string* error) {
    fdds::TypeSupport type(factory());
    // Matching is by type name (the types of one IDL). No XTypes type
    // information or type object goes out with discovery: Cyclone DDS 0.10
    // rejects the whole announcement of an endpoint whose TYPE_INFORMATION
    // Fast DDS 2.9 writes for a type with an enum (ActuatorCommand), so a
    // reader of another vendor would never see that writer
    // (tests/interop/cyclone_interop.sh).
    type->auto_fill_type_information(false);
    type->auto_fill_type_object(false);
    const std::string type_name = type.get_type_name();
    if (participant->find_type(type_name).empty() && type.register_type(participant) != ReturnCode_t::RETCODE_OK) {
      SetError(error, "cannot register type " + type_name);
      return nullptr;
    }
    if (const auto it = topics.find(name); it != topics.end()) {
      if (it->second->get_type_name() != type_name) {
        SetError(error, "topic " + std::string(name) + " already has type " + it->second->get_type_name() +
                            ", not " + type_name);
        return nullptr;
      }
      return it->second;
    }
    fdds::Topic* topic = participant->create_topic(std::string(name), type_name, fdds::TOPIC_QOS_DEFAULT);
    if (!topic) {
      SetError(error, "cannot create topic " + std::string(name) + " of type " + type_name);
      return nullptr;
    }
    topics.emplace(std::string(name), topic);
    return topic;
  }
};

// The matched endpoints, kept by the Fast DDS listener thread: how many,
// and which (each match and unmatch names the remote endpoint's GUID).
class MatchCount {
 public:
  using Guid = std::array<std::uint8_t, 16>;

  void Set(const fdds::MatchedStatus& s, const fdds::InstanceHandle_t& last) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      count_ = s.current_count;
      Guid g;
      for (std::size_t i = 0; i < g.size(); ++i) g[i] = last.value[i];
      const auto it = std::find(peers_.begin(), peers_.end(), g);
      if (s.current_count_change > 0 && it == peers_.end()) peers_.push_back(g);
      if (s.current_count_change < 0 && it != peers_.end()) peers_.erase(it);
    }
    cv_.notify_all();
  }
  int Get() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return count_;
  }
  bool WaitFor(int n, std::chrono::milliseconds timeout) const {
    std::unique_lock<std::mutex> lock(mutex_);
    return cv_.wait_for(lock, timeout, [&] { return count_ >= n; });
  }
  std::vector<Guid> Peers() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return peers_;
  }
  // An endpoint of the participant of `guid` (its 12-byte prefix) matched.
  bool WaitForParticipant(const Guid& guid, std::chrono::milliseconds timeout) const {
    auto same = [&guid](const Guid& g) { return std::equal(g.begin(), g.begin() + 12, guid.begin()); };
    std::unique_lock<std::mutex> lock(mutex_);
    return cv_.wait_for(lock, timeout, [&] { return std::any_of(peers_.begin(), peers_.end(), same); });
  }

 private:
  mutable std::mutex mutex_;
  mutable std::condition_variable cv_;
  int count_ = 0;
  std::vector<Guid> peers_;
};

struct WriterImpl final : fdds::DataWriterListener {
  std::shared_ptr<ParticipantImpl> owner;  // keeps the publisher alive
  fdds::DataWriter* writer = nullptr;
  MatchCount matched;

  explicit WriterImpl(std::shared_ptr<ParticipantImpl> o) : owner(std::move(o)) {}
  WriterImpl(const WriterImpl&) = delete;
  WriterImpl& operator=(const WriterImpl&) = delete;
  ~WriterImpl() override {
    // The writer goes before its listener (this object's base).
    if (writer) {
      std::lock_guard<std::mutex> lock(owner->mutex);
      owner->publisher->delete_datawriter(writer);
    }
  }
  void on_publication_matched(fdds::DataWriter*, const fdds::PublicationMatchedStatus& s) override {
    matched.Set(s, s.last_subscription_handle);
  }
};

struct ReaderImpl final : fdds::DataReaderListener {
  std::shared_ptr<ParticipantImpl> owner;  // keeps the subscriber alive
  fdds::Subscriber* subscriber = nullptr;  // the one that made `reader`
  fdds::DataReader* reader = nullptr;
  MatchCount matched;
  // WaitTake waits on DATA_AVAILABLE (the reader's StatusCondition) or the
  // guard condition that Wake() triggers.
  fdds::WaitSet waitset;
  fdds::GuardCondition wake;
  fdds::ConditionSeq active;

  explicit ReaderImpl(std::shared_ptr<ParticipantImpl> o) : owner(std::move(o)) {}
  ReaderImpl(const ReaderImpl&) = delete;
  ReaderImpl& operator=(const ReaderImpl&) = delete;
  ~ReaderImpl() override {
    if (!reader) return;
    waitset.detach_condition(reader->get_statuscondition());
    waitset.detach_condition(wake);
    std::lock_guard<std::mutex> lock(owner->mutex);
    subscriber->delete_datareader(reader);
  }
  void on_subscription_matched(fdds::DataReader*, const fdds::SubscriptionMatchedStatus& s) override {
    matched.Set(s, s.last_publication_handle);
  }
  // Reader::OnData's callback, called under its mutex: calls never overlap,
  // and replacing it waits for a call in progress.
  std::mutex on_data_mutex;
  std::function<void()> on_data;
  void on_data_available(fdds::DataReader*) override {
    std::lock_guard<std::mutex> lock(on_data_mutex);
    if (on_data) on_data();
  }
};

void WriterImplDeleter::operator()(WriterImpl* p) const noexcept { delete p; }
void ReaderImplDeleter::operator()(ReaderImpl* p) const noexcept { delete p; }

bool UntypedWriter::Write(const void* sample) noexcept {
  // DataWriter::write takes a non-const pointer but only reads the sample.
  return impl_->writer->write(const_cast<void*>(sample));
}

int UntypedWriter::matched() const noexcept { return impl_->matched.Get(); }

bool UntypedWriter::WaitForMatch(int n, std::chrono::milliseconds timeout) const noexcept {
  return impl_->matched.WaitFor(n, timeout);
}

std::vector<std::string> UntypedWriter::MatchedParticipants() const {
  std::vector<std::string> out;
  for (const auto& g : impl_->matched.Peers()) {
    frtps::GuidPrefix_t prefix;
    std::copy_n(g.begin(), 12, prefix.value);
    out.push_back(DiscoveryListener::Hex(prefix));
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

bool UntypedWriter::WaitForReaderOf(const std::array<std::uint8_t, 16>& guid,
                                    std::chrono::milliseconds timeout) const noexcept {
  return impl_->matched.WaitForParticipant(guid, timeout);
}

namespace {

std::int64_t TimeNs(const eprosima::fastrtps::rtps::Time_t& t) {
  return static_cast<std::int64_t>(t.seconds()) * 1'000'000'000 + static_cast<std::int64_t>(t.nanosec());
}

void FillMeta(const fdds::SampleInfo& info, SampleMeta* meta) {
  meta->source_unix_ns = TimeNs(info.source_timestamp);
  for (std::size_t i = 0; i < 16; ++i) meta->writer_guid[i] = info.publication_handle.value[i];
  meta->reception_mono_ns = 0;
  const std::int64_t rx_real = TimeNs(info.reception_timestamp);
  if (rx_real <= 0) return;
  timespec mono{}, real{};
  clock_gettime(CLOCK_MONOTONIC, &mono);
  clock_gettime(CLOCK_REALTIME, &real);
  const std::int64_t mono_ns = std::int64_t{mono.tv_sec} * 1'000'000'000 + mono.tv_nsec;
  const std::int64_t real_ns = std::int64_t{real.tv_sec} * 1'000'000'000 + real.tv_nsec;
  const std::int64_t age = real_ns - rx_real;
  // A stamp from the future, or older than a second, is not this sample's
  // reception on this clock: none rather than a wrong one.
  if (age < 0 || age > 1'000'000'000) return;
  meta->reception_mono_ns = mono_ns - age;
}

// Skips samples without data (instance state changes): the callers want
// valid samples only.
bool TakeValid(fdds::DataReader* reader, void* sample, fdds::SampleInfo* info) {
  while (reader->take_next_sample(sample, info) == ReturnCode_t::RETCODE_OK)
    if (info->valid_data) return true;
  return false;
}

}  // namespace

bool UntypedReader::Take(void* sample, SampleMeta* meta) noexcept {
  fdds::SampleInfo info;
  if (!TakeValid(impl_->reader, sample, &info)) return false;
  if (meta) FillMeta(info, meta);
  return true;
}

bool UntypedReader::TakeWithWriter(void* sample, std::array<std::uint8_t, 16>* writer_guid) noexcept {
  fdds::SampleInfo info;
  if (!TakeValid(impl_->reader, sample, &info)) return false;
  for (std::size_t i = 0; i < writer_guid->size(); ++i) (*writer_guid)[i] = info.publication_handle.value[i];
  return true;
}

bool UntypedReader::WaitTake(void* sample, std::chrono::nanoseconds timeout, SampleMeta* meta) noexcept {
  using Clock = std::chrono::steady_clock;
  const Clock::time_point deadline = Clock::now() + timeout;
  for (;;) {
    if (Take(sample, meta)) return true;
    if (impl_->wake.get_trigger_value()) {
      impl_->wake.set_trigger_value(false);  // one Wake() ends one wait
      return false;
    }
    const auto left = std::chrono::duration_cast<std::chrono::nanoseconds>(deadline - Clock::now()).count();
    if (left <= 0) return false;
    const std::int64_t kCapNs = 3600LL * 1'000'000'000LL;  // Duration_t holds 32-bit seconds
    const std::int64_t wait_ns = std::min<std::int64_t>(left, kCapNs);
    const Duration wait(static_cast<std::int32_t>(wait_ns / 1'000'000'000),
                                static_cast<std::uint32_t>(wait_ns % 1'000'000'000));
    // OK (data or wake) or TIMEOUT: either way the loop re-checks both.
    (void)impl_->waitset.wait(impl_->active, wait);
  }
}

void UntypedReader::Wake() noexcept { impl_->wake.set_trigger_value(true); }

void UntypedReader::OnData(std::function<void()> f) noexcept {
  // set_listener is never called with on_data_mutex held: a DDS thread in
  // on_data_available waits for that mutex, and set_listener may wait for
  // the DDS thread's callback to end.
  fdds::StatusMask mask = fdds::StatusMask::subscription_matched();
  const bool on = static_cast<bool>(f);
  if (on) mask << fdds::StatusMask::data_available();
  if (!on) (void)impl_->reader->set_listener(impl_.get(), mask);  // no new calls
  {
    std::lock_guard<std::mutex> lock(impl_->on_data_mutex);  // a call in progress ends first
    impl_->on_data = std::move(f);
  }
  if (!on) return;
  (void)impl_->reader->set_listener(impl_.get(), mask);
  std::lock_guard<std::mutex> lock(impl_->on_data_mutex);
  if (impl_->on_data) impl_->on_data();  // the samples that came before
}

int UntypedReader::matched() const noexcept { return impl_->matched.Get(); }

bool UntypedReader::WaitForMatch(int n, std::chrono::milliseconds timeout) const noexcept {
  return impl_->matched.WaitFor(n, timeout);
}

std::uint64_t UntypedReader::LostSamples() const noexcept {
  fdds::SampleLostStatus s;
  if (impl_->reader->get_sample_lost_status(s) != ReturnCode_t::RETCODE_OK) return 0;
  return static_cast<std::uint64_t>(std::max(0, s.total_count));
}

}  // namespace detail

std::string PartitionError(std::string_view partition) {
  // Quoted for the message: printable characters as they are, the rest as \xNN.
  std::string shown;
  for (const char ch : partition.substr(0, kMaxPartitionLength + 16)) {
    const auto u = static_cast<unsigned char>(ch);
    if (u >= 0x20 && u <= 0x7E) {
      shown += ch;
    } else {
      char hex[8];
      std::snprintf(hex, sizeof hex, "\\x%02X", u);
      shown += hex;
    }
  }
  if (partition.size() > kMaxPartitionLength + 16) shown += "...";
  const std::string head = "DDS partition '" + shown + "'";
  if (partition.empty())
    return "DDS partition '' is empty (it would be the default partition, shared with every DDS application)";
  if (partition.size() > kMaxPartitionLength)
    return head + " is " + std::to_string(partition.size()) + " bytes long (at most " +
           std::to_string(kMaxPartitionLength) + ")";
  for (const char ch : partition) {
    const auto u = static_cast<unsigned char>(ch);
    if (ch == '*' || ch == '?' || ch == '[' || ch == ']' || ch == '\\')
      return head + " contains '" + std::string(1, ch) + "' (a pattern character: it would match other partitions)";
    if (u == ' ' || u == '\t' || u == '\n' || u == '\r' || u == '\v' || u == '\f')
      return head + " contains whitespace";
    if (u < 0x20 || u == 0x7F) return head + " contains a control character";
    if (u > 0x7E) return head + " contains a non-ASCII byte";
  }
  return "";
}

std::string RigNameError(std::string_view name) {
  if (name.empty()) return "rig name '' is empty";
  if (name.size() > kMaxRigNameLength)
    return "rig name '" + std::string(name.substr(0, kMaxRigNameLength)) + "...' is " + std::to_string(name.size()) +
           " characters long (at most " + std::to_string(kMaxRigNameLength) + ")";
  for (const char ch : name) {
    const bool ok = (ch >= 'A' && ch <= 'Z') || (ch >= 'a' && ch <= 'z') || (ch >= '0' && ch <= '9') || ch == '_' ||
                    ch == '-' || ch == '.';
    if (!ok) {
      const auto u = static_cast<unsigned char>(ch);
      char shown[8];
      if (u >= 0x21 && u <= 0x7E)
        std::snprintf(shown, sizeof shown, "'%c'", ch);
      else
        std::snprintf(shown, sizeof shown, "\\x%02X", u);
      return "rig name '" + std::string(name) + "' contains " + shown + " (allowed: A-Z a-z 0-9 _ . -)";
    }
  }
  return "";
}

std::string RigNameFromUserData(std::string_view user_data) {
  constexpr std::string_view kKey = "xvert_rig=";
  std::size_t at = 0;
  while ((at = user_data.find(kKey, at)) != std::string_view::npos) {
    if (at == 0 || user_data[at - 1] == ';') {
      const std::size_t begin = at + kKey.size();
      const std::size_t end = user_data.find(';', begin);
      if (end == std::string_view::npos) return "";  // not terminated: not ours
      return std::string(user_data.substr(begin, end - begin));
    }
    at += kKey.size();
  }
  return "";
}

std::vector<std::pair<std::string, std::string>> SecurityProperties(const DdsConfig::Security& s, std::string* error) {
  std::vector<std::pair<std::string, std::string>> out;
  if (!s.enabled) return out;
  if (std::find(std::begin(kSecurityRoles), std::end(kSecurityRoles), s.role) == std::end(kSecurityRoles)) {
    SetError(error, "DDS Security: unknown role '" + s.role + "' (simulator, server, monitor, tuner or responder)");
    return out;
  }
  if (s.directory.empty()) {
    SetError(error, "DDS Security: no directory of security files");
    return out;
  }
  namespace fs = std::filesystem;
  const fs::path dir = fs::absolute(s.directory);
  struct File {
    const char* property;
    std::string name;
  };
  const File files[] = {
      {"dds.sec.auth.builtin.PKI-DH.identity_ca", "ca.pem"},
      {"dds.sec.auth.builtin.PKI-DH.identity_certificate", s.role + ".pem"},
      {"dds.sec.auth.builtin.PKI-DH.private_key", s.role + ".key"},
      {"dds.sec.access.builtin.Access-Permissions.permissions_ca", "ca.pem"},
      {"dds.sec.access.builtin.Access-Permissions.governance", "governance.p7s"},
      {"dds.sec.access.builtin.Access-Permissions.permissions", "permissions_" + s.role + ".p7s"},
  };
  std::vector<std::pair<std::string, std::string>> props = {
      {"dds.sec.auth.plugin", "builtin.PKI-DH"},
      {"dds.sec.access.plugin", "builtin.Access-Permissions"},
      {"dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC"},
  };
  for (const File& f : files) {
    const fs::path p = dir / f.name;
    std::error_code ec;
    if (!fs::is_regular_file(p, ec)) {
      SetError(error, "DDS Security: " + p.string() + " not found (make the rig's files with scripts/security_setup.sh " +
                          dir.string() + ", or turn security off with --no-security)");
      return out;
    }
    props.emplace_back(f.property, "file://" + p.string());
  }
  return props;
}

std::unique_ptr<Participant> Participant::Create(const DdsConfig& config, std::string* error) noexcept try {
  if (const std::string why = PartitionError(config.partition); !why.empty()) {
    SetError(error, why);
    return nullptr;
  }
  if (!config.rig_name.empty()) {
    if (const std::string why = RigNameError(config.rig_name); !why.empty()) {
      SetError(error, why);
      return nullptr;
    }
  }
  if (config.domain_id < 0 || config.domain_id > kMaxDomainId) {
    SetError(error, "DDS domain id " + std::to_string(config.domain_id) + " is out of range [0, 232]");
    return nullptr;
  }
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  const ReturnCode_t ok = ReturnCode_t::RETCODE_OK;
  const bool from_file = !config.qos_file.empty();

  // 1. Participant QoS: the file's profile or the built-in one, then the
  //    name, transports and peers of this process.
  fdds::DomainParticipantQos pqos = BuiltinParticipantQos();
  if (from_file) {
    // Loading a file a second time is harmless (Fast DDS skips it).
    if (factory->load_XML_profiles_file(config.qos_file) != ok) {
      SetError(error, config.qos_file + ": Fast DDS cannot load these XML profiles (its log says why)");
      return nullptr;
    }
    if (factory->get_participant_qos_from_profile(kParticipantProfile, pqos) != ok) {
      SetError(error, config.qos_file + ": no participant profile '" + kParticipantProfile + "'");
      return nullptr;
    }
  }
  pqos.name(config.participant_name);
  // A Fast DDS Discovery Server named by ROS_DISCOVERY_SERVER (ROS 2's
  // variable, "ip:port;ip:port", the position being the server's id): Fast
  // DDS itself makes every participant of simple discovery a CLIENT of those
  // servers. A client learns only of the endpoints that match its own, so a
  // participant that tracks discovery (a monitor of the domain, which must
  // learn of every rig before it has any reader in its partition) is made a
  // SUPER_CLIENT of the same servers: it learns of everything the servers know.
  const char* ds_env = std::getenv(eprosima::fastdds::rtps::DEFAULT_ROS2_MASTER_URI);
  if (config.track_discovery && ds_env && *ds_env) {
    eprosima::fastdds::rtps::RemoteServerList_t servers;
    if (eprosima::fastdds::rtps::load_environment_server_info(servers) && !servers.empty()) {
      auto& discovery = pqos.wire_protocol().builtin.discovery_config;
      discovery.discoveryProtocol = frtps::DiscoveryProtocol_t::SUPER_CLIENT;
      discovery.m_DiscoveryServers = servers;
    }
  }
  if (!config.rig_name.empty()) {
    const std::string announce = "xvert_rig=" + config.rig_name + ";";
    pqos.user_data().data_vec(std::vector<eprosima::fastrtps::rtps::octet>(announce.begin(), announce.end()));
  }
  if (!ConfigureTransports(config, &pqos, error)) return nullptr;
  if (config.security.enabled) {
    std::string why;
    const auto props = SecurityProperties(config.security, &why);
    if (props.empty()) {
      SetError(error, why);
      return nullptr;
    }
    for (const auto& [name, value] : props) pqos.properties().properties().emplace_back(name, value);
  }

  auto impl = std::make_shared<detail::ParticipantImpl>();
  impl->config = config;
  if (config.track_discovery) impl->discovery = std::make_unique<detail::DiscoveryListener>();
  impl->participant = factory->create_participant(static_cast<fdds::DomainId_t>(config.domain_id), pqos,
                                                  impl->discovery.get(), fdds::StatusMask::none());
  if (!impl->participant) {
    SetError(error, "cannot create a DDS participant on domain " + std::to_string(config.domain_id) +
                        (config.security.enabled ? " with the DDS Security identity '" + config.security.role +
                                                       "' of " + config.security.directory
                                                 : std::string()) +
                        " (the Fast DDS log says why)");
    return nullptr;
  }

  // 2. One publisher and one subscriber, in the rig's partition.
  fdds::PublisherQos pub_qos = fdds::PUBLISHER_QOS_DEFAULT;
  fdds::SubscriberQos sub_qos = fdds::SUBSCRIBER_QOS_DEFAULT;
  if (!config.partition.empty()) {
    pub_qos.partition().push_back(config.partition.c_str());
    sub_qos.partition().push_back(config.partition.c_str());
  }
  impl->publisher = impl->participant->create_publisher(pub_qos);
  impl->subscriber = impl->publisher ? impl->participant->create_subscriber(sub_qos) : nullptr;
  if (!impl->subscriber) {
    SetError(error, "cannot create the DDS publisher or subscriber in partition '" + config.partition + "'");
    return nullptr;  // ~ParticipantImpl deletes what was made
  }

  // 3. Endpoint QoS of both families, resolved once.
  for (Qos q : {Qos::kPeriodic, Qos::kStats}) {
    const std::size_t i = QosIndex(q);
    if (from_file) {
      if (impl->publisher->get_datawriter_qos_from_profile(ProfileName(q), impl->writer_qos[i]) != ok ||
          impl->subscriber->get_datareader_qos_from_profile(ProfileName(q), impl->reader_qos[i]) != ok) {
        SetError(error, config.qos_file + ": no data_writer and data_reader profiles '" + ProfileName(q) + "'");
        return nullptr;
      }
    } else {
      impl->writer_qos[i] = BuiltinWriterQos(q);
      impl->reader_qos[i] = BuiltinReaderQos(q);
    }
    if (q == Qos::kPeriodic) {
      // Qos::kLockstep: the periodic QoS, reliable (see participant.hpp).
      fdds::DataWriterQos& lw = impl->writer_qos[QosIndex(Qos::kLockstep)];
      fdds::DataReaderQos& lr = impl->reader_qos[QosIndex(Qos::kLockstep)];
      lw = impl->writer_qos[i];
      lr = impl->reader_qos[i];
      lw.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
      lw.reliability().max_blocking_time = Duration(0, 100'000'000);
      lw.history().depth = 8;
      lr.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
      lr.history().depth = 8;
      if (!config.shared_memory) {
        lw.data_sharing().off();
        lr.data_sharing().off();
      }
    }
    if (!config.shared_memory) {
      // Data sharing would bypass the transports between processes that
      // see the same /dev/shm, network namespaces included.
      impl->writer_qos[i].data_sharing().off();
      impl->reader_qos[i].data_sharing().off();
    }
  }
  return std::unique_ptr<Participant>(new Participant(std::move(impl)));
} catch (const std::exception& e) {
  SetError(error, std::string("DDS participant: ") + e.what());
  return nullptr;
}

Participant::Participant(std::shared_ptr<detail::ParticipantImpl> impl) noexcept : impl_(std::move(impl)) {}

Participant::~Participant() = default;

const DdsConfig& Participant::config() const noexcept { return impl_->config; }

std::vector<DiscoveredParticipant> Participant::Discovered(std::string_view partition) const {
  return impl_->discovery ? impl_->discovery->Snapshot(partition) : std::vector<DiscoveredParticipant>{};
}

std::vector<std::string> Participant::DiscoveredPartitions() const {
  return impl_->discovery ? impl_->discovery->Partitions() : std::vector<std::string>{};
}

std::optional<DiscoveredParticipant> Participant::OwnerOf(const std::array<std::uint8_t, 16>& endpoint_guid) const {
  if (!impl_->discovery) return std::nullopt;
  frtps::GUID_t g;
  for (std::size_t i = 0; i < 12; ++i) g.guidPrefix.value[i] = endpoint_guid[i];
  for (std::size_t i = 0; i < 4; ++i) g.entityId.value[i] = endpoint_guid[12 + i];
  return impl_->discovery->Owner(g, impl_->config.partition);
}

std::string Participant::GuidPrefix() const {
  return detail::DiscoveryListener::Hex(impl_->participant->guid().guidPrefix);
}

detail::WriterImplPtr Participant::MakeWriterImpl(std::string_view topic_name, detail::TypeFactory factory, Qos q,
                                                  std::string* error) noexcept try {
  detail::WriterImplPtr w(new detail::WriterImpl(impl_));
  std::lock_guard<std::mutex> lock(impl_->mutex);
  fdds::Topic* topic = impl_->GetTopic(topic_name, factory, error);
  if (!topic) return nullptr;
  w->writer = impl_->publisher->create_datawriter(topic, impl_->writer_qos[QosIndex(q)], w.get(),
                                                  fdds::StatusMask::publication_matched());
  if (!w->writer) {
    SetError(error, "cannot create a DDS writer on " + std::string(topic_name) + " with QoS '" + ProfileName(q) +
                        "' (the Fast DDS log says why)");
    return nullptr;
  }
  return w;
} catch (const std::exception& e) {
  SetError(error, "DDS writer on " + std::string(topic_name) + ": " + e.what());
  return nullptr;
}

detail::ReaderImplPtr Participant::MakeReaderImpl(std::string_view topic_name, detail::TypeFactory factory, Qos q,
                                                  int history_depth, std::string_view partition,
                                                  std::string* error) noexcept try {
  detail::ReaderImplPtr r(new detail::ReaderImpl(impl_));
  fdds::DataReaderQos qos = impl_->reader_qos[QosIndex(q)];
  if (history_depth > 0) {
    qos.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
    qos.history().depth = history_depth;
    auto& limits = qos.resource_limits();
    limits.max_samples_per_instance = std::max(limits.max_samples_per_instance, history_depth);
    limits.max_samples = std::max(limits.max_samples, history_depth);
  }
  {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    fdds::Topic* topic = impl_->GetTopic(topic_name, factory, error);
    if (!topic) return nullptr;
    r->subscriber = impl_->SubscriberFor(partition, error);
    if (!r->subscriber) return nullptr;
    r->reader = r->subscriber->create_datareader(topic, qos, r.get(), fdds::StatusMask::subscription_matched());
  }
  if (!r->reader) {
    SetError(error, "cannot create a DDS reader on " + std::string(topic_name) + " with QoS '" + ProfileName(q) +
                        "' (the Fast DDS log says why)");
    return nullptr;
  }
  fdds::StatusCondition& data = r->reader->get_statuscondition();
  data.set_enabled_statuses(fdds::StatusMask::data_available());
  if (r->waitset.attach_condition(data) != ReturnCode_t::RETCODE_OK ||
      r->waitset.attach_condition(r->wake) != ReturnCode_t::RETCODE_OK) {
    SetError(error, "cannot attach the wait conditions of the reader on " + std::string(topic_name));
    return nullptr;
  }
  r->active.reserve(2);
  return r;
} catch (const std::exception& e) {
  SetError(error, "DDS reader on " + std::string(topic_name) + ": " + e.what());
  return nullptr;
}

}  // namespace xvert::dds
