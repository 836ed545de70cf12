// DDS Security with per-role permissions (issue "Safe on a shared network", item 6;
// docs/security.md), with the real node binaries: a secure master + proxy + slave runs at 1 kHz;
// a participant from a foreign CA, an unsecured participant, and a valid identity writing a topic
// its permissions do not grant deliver nothing (what arrives at the nodes is checked, since
// refused peers log nothing); a tampered, expired or missing keystore file makes a node exit 2
// naming the file; the keystore `teleop launch` keeps for a setup is created, completed and
// checked, never silently replaced.
#include "process.hpp"

#include <teleop/config/config.hpp>
#include <teleop/dds/participant.hpp>
#include <teleop/dds/security.hpp>
#include <teleop/rt/clock.hpp>

#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <sstream>
#include <thread>
#include <vector>

namespace teleop::testing {
namespace {

namespace fs = std::filesystem;
using teleop_msgs::msg::ForceCommand;
using teleop_msgs::msg::MasterState;
using teleop_msgs::msg::ProxyState;
using teleop_msgs::msg::SlaveState;

std::string Slurp(const fs::path& path) {
  std::ifstream in(path);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

/// A scratch directory per test process with two keystores: `keys` (made by `teleop keys
/// create`, slave 1) and `foreign` (another CA, same role names).
class SecurityTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::path("/tmp") / ("teleop_security_" + std::to_string(getpid()));
    fs::remove_all(root_);
    fs::create_directories(root_);
    keys_ = (root_ / "keys").string();
    Process create(BinDir() + "/teleop", {"keys", "create", keys_, "--slaves", "1", "--days", "2"},
                   (root_ / "keys.log").string());
    ASSERT_TRUE(create.Wait(30.0));
    ASSERT_EQ(create.ExitCode(), 0) << create.Log();
    dds::KeystoreOptions foreign;
    dds::CreateKeystore((root_ / "foreign").string(), foreign);
    dds_.domain = 30 + static_cast<int>(getpid() % 190);
    dds_.name_space = "sec" + std::to_string(getpid());
    config_ =
        WriteTempFile("security_" + std::to_string(getpid()) + ".yaml",
                      "trajectory:\n"
                      "  curve: {type: line, start: [-10.0, 0.0, 0.0], end: [10.0, 0.0, 0.0]}\n"
                      "  speed: {type: constant, speed: 0.05}\n"
                      "operator: {type: tracking, hand_stiffness: 50.0, hand_damping: 2.0, "
                      "lead_time: 0.05}\n"
                      "dds: {domain: " +
                          std::to_string(dds_.domain) + ", namespace: " + dds_.name_space +
                          "}\n"
                          "slaves:\n  - {id: 1}\n");
  }
  void TearDown() override {
    nodes_.clear();
    CleanSharedMemory();
    fs::remove_all(root_);
  }

  std::unique_ptr<Process> Node(const std::string& binary, std::vector<std::string> args,
                                const std::string& keystore) {
    std::vector<std::string> all = {"--config", config_, "--secure", keystore};
    all.insert(all.end(), args.begin(), args.end());
    return std::make_unique<Process>(BinDir() + "/" + binary, all,
                                     (root_ / (binary + ".log")).string());
  }
  void StartSecureSystem() {
    nodes_.push_back(Node("slave_node", {"--slave-id", "1"}, keys_));
    nodes_.push_back(Node("proxy_node", {}, keys_));
    nodes_.push_back(Node("master_node", {}, keys_));
  }
  config::DdsConfig Secure(const std::string& keystore) const {
    config::DdsConfig d = dds_;
    d.security_dir = keystore;
    return d;
  }
  std::string Logs() const {
    std::string text;
    for (const auto& n : nodes_) text += n->Log() + "\n";
    return text;
  }
  /// Runs `binary` against `keystore` and expects it to refuse to start: exit 2, `file` named.
  void ExpectRefused(const std::string& binary, const std::string& keystore,
                     const std::string& file, const std::string& reason) {
    std::vector<std::string> extra;
    if (binary == "slave_node") extra = {"--slave-id", "1"};
    auto node = Node(binary, extra, keystore);
    ASSERT_TRUE(node->Wait(20.0)) << binary << " did not refuse to start\n" << node->Log();
    EXPECT_EQ(node->ExitCode(), 2) << node->Log();
    EXPECT_NE(node->Log().find(file), std::string::npos) << node->Log();
    EXPECT_NE(node->Log().find(reason), std::string::npos) << node->Log();
  }

  fs::path root_;
  std::string keys_;
  std::string config_;
  config::DdsConfig dds_;
  std::vector<std::unique_ptr<Process>> nodes_;
};

/// Counts samples and remembers the newest master state.
struct Watch {
  /// `intruder`: only what a proxy may read (master and slave states), no force-command reader
  /// (it would match the intruder's own writer).
  explicit Watch(dds::Participant& p, bool intruder = false) {
    master = p.MakeReader<MasterState>([this](const MasterState& m) {
      std::lock_guard<std::mutex> lock(mutex);
      if (m.source_id() != last_master.source_id() && master_states > 0) ++master_source_changes;
      last_master = m;
      ++master_states;
    });
    slave = p.MakeReader<SlaveState>([this](const SlaveState&) { ++slave_states; });
    if (intruder) return;
    proxy = p.MakeReader<ProxyState>([this](const ProxyState&) { ++proxy_states; });
    command = p.MakeReader<ForceCommand>([this](const ForceCommand& c) {
      std::lock_guard<std::mutex> lock(mutex);
      ++commands;
      sources.push_back(c.source_id());
      if (sources.size() > 4096) sources.erase(sources.begin(), sources.begin() + 2048);
    });
  }
  MasterState Master() {
    std::lock_guard<std::mutex> lock(mutex);
    return last_master;
  }
  bool SawSource(std::uint32_t id) {
    std::lock_guard<std::mutex> lock(mutex);
    for (std::uint32_t s : sources)
      if (s == id) return true;
    return false;
  }
  std::mutex mutex;
  MasterState last_master;
  std::uint64_t master_source_changes = 0;  ///< Master states from another source than before.
  std::vector<std::uint32_t> sources;
  std::atomic<std::uint64_t> master_states{0}, proxy_states{0}, slave_states{0}, commands{0};
  std::unique_ptr<dds::Reader<MasterState>> master;
  std::unique_ptr<dds::Reader<ProxyState>> proxy;
  std::unique_ptr<dds::Reader<SlaveState>> slave;
  std::unique_ptr<dds::Reader<ForceCommand>> command;
};

/// Waits until the master renders commands (status commanded, commands accepted).
bool WaitCommanded(Watch& watch, double timeout_s) {
  const std::int64_t until = rt::MonotonicNs() + static_cast<std::int64_t>(timeout_s * 1e9);
  while (rt::MonotonicNs() < until) {
    const MasterState m = watch.Master();
    if (m.status() == static_cast<std::uint8_t>(dds::MasterStatus::kCommanded) &&
        m.commands_accepted() > 200 && watch.slave_states > 200) {
      return true;
    }
    SleepS(0.02);
  }
  return false;
}

ForceCommand Command(std::uint32_t source, std::uint64_t seq, const MasterState& m) {
  ForceCommand c;
  c.seq(seq);
  c.stamp_ns(rt::MonotonicNs());
  c.source_id(source);
  c.master_seq(m.seq());
  c.master_stamp_ns(m.stamp_ns());
  c.force({0.0, 0.0, 2.0});
  return c;
}

namespace fdds = eprosima::fastdds::dds;

/// A participant made with Fast DDS directly, so that its identity CA and its permissions CA can
/// differ (the project's Participant takes both from one keystore): what an attacker holding a
/// valid identity does when it signs itself permissions with a CA of its own. Locally its
/// permissions verify (against its own CA), so Fast DDS lets it create any writer; the nodes
/// verify them against the keystore's CA.
class ForgedParticipant {
 public:
  /// `with_state`: also a master/state writer (besides the force_command one).
  ForgedParticipant(const config::DdsConfig& d,
                    const std::vector<std::pair<std::string, std::string>>& properties,
                    bool with_state = true) {
    auto* factory = fdds::DomainParticipantFactory::get_instance();
    fdds::DomainParticipantQos qos = factory->get_default_participant_qos();
    qos.name("teleop_forged");
    // Where the nodes listen (dds/src/participant.cpp): UDPv4 on loopback, unicast discovery.
    auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
    udp->interfaceWhiteList = {"127.0.0.1"};
    udp->maxInitialPeersRange = 48;
    qos.transport().use_builtin_transports = false;
    qos.transport().user_transports.push_back(udp);
    eprosima::fastrtps::rtps::Locator_t peer;
    eprosima::fastrtps::rtps::IPLocator::setIPv4(peer, 127, 0, 0, 1);
    qos.wire_protocol().builtin.initialPeersList.push_back(peer);
    for (const auto& [name, value] : properties)
      qos.properties().properties().emplace_back(name, value);
    participant_ = factory->create_participant(d.domain, qos);
    if (participant_ == nullptr)
      throw std::runtime_error("the forged participant was refused locally");
    publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
    command_ =
        MakeWriter(new teleop_msgs::msg::ForceCommandPubSubType(), d, dds::TopicId::kForceCommand);
    if (with_state) {
      state_ =
          MakeWriter(new teleop_msgs::msg::MasterStatePubSubType(), d, dds::TopicId::kMasterState);
    }
  }
  ~ForgedParticipant() {
    participant_->delete_contained_entities();
    fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
  }
  ForgedParticipant(const ForgedParticipant&) = delete;
  ForgedParticipant& operator=(const ForgedParticipant&) = delete;

  void Write(ForceCommand c) { command_->write(&c); }
  void Write(MasterState m) {
    if (state_ != nullptr) state_->write(&m);
  }
  int MatchedReaders() const {
    int n = 0;
    for (fdds::DataWriter* w : {command_, state_}) {
      if (w == nullptr) continue;
      fdds::PublicationMatchedStatus status;
      w->get_publication_matched_status(status);
      n += status.current_count;
    }
    return n;
  }

 private:
  fdds::DataWriter* MakeWriter(fdds::TopicDataType* type, const config::DdsConfig& d,
                               dds::TopicId id) {
    fdds::TypeSupport support(type);
    support.register_type(participant_);
    fdds::Topic* topic = participant_->create_topic(
        dds::TopicName(d.name_space, id), support.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
    fdds::DataWriter* writer =
        topic ? publisher_->create_datawriter(topic, dds::DefaultWriterQos(id)) : nullptr;
    if (writer == nullptr) throw std::runtime_error("the forged writer was refused locally");
    return writer;
  }
  fdds::DomainParticipant* participant_ = nullptr;
  fdds::Publisher* publisher_ = nullptr;
  fdds::DataWriter* command_ = nullptr;
  fdds::DataWriter* state_ = nullptr;
};

TEST_F(SecurityTest, SecureSystemRunsAt1kHz) {
  StartSecureSystem();
  dds::Participant monitor(Secure(keys_), "teleop_test_monitor",
                           dds::SecurityRole{dds::RoleKind::kMonitor, 0});
  Watch watch(monitor);
  ASSERT_TRUE(WaitCommanded(watch, 20.0)) << Logs();
  // Each node's rate from its own sequence numbers and stamps (+1 per cycle, per command, per
  // cycle), over ten windows of 0.2 s, and their medians, so that neither one stall of a loaded
  // machine nor the monitor's own decryption (at load ~12 it received 110-135 Hz of loops that
  // ran at > 260 Hz) decides. Master and slave time their own 1 kHz loops: at least 300 Hz
  // median on a loaded machine (429 Hz seen at load ~12, 600 Hz and more on an idle one). The
  // proxy steps once per master state it receives, decrypted: on an idle machine ~1 kHz, at load
  // ~12 53-63 Hz were seen (and > 260 Hz a minute earlier), so here it must only show that the
  // secured chain closes: at least 20 Hz of commands sent and accepted; a blocked chain sends
  // none. One command per master state, each accepted, every period, is exact in lockstep
  // (Lockstep.EveryMasterStateIsAnsweredAndAcceptedEveryPeriod, tests/sim/lockstep_test.cpp).
  struct Last {
    std::mutex mutex;
    std::uint64_t proxy_seq = 0, slave_seq = 0;
    std::int64_t proxy_stamp = 0, slave_stamp = 0;
  } last;
  auto proxy_reader = monitor.MakeReader<ProxyState>([&last](const ProxyState& p) {
    std::lock_guard<std::mutex> lock(last.mutex);
    last.proxy_seq = p.seq();
    last.proxy_stamp = p.stamp_ns();
  });
  auto slave_reader = monitor.MakeReader<SlaveState>([&last](const SlaveState& m) {
    std::lock_guard<std::mutex> lock(last.mutex);
    last.slave_seq = m.seq();
    last.slave_stamp = m.stamp_ns();
  });
  SleepS(0.5);  // Their discovery.
  struct Mark {
    std::uint64_t master_seq, proxy_seq, slave_seq, received;
    std::int64_t master_stamp, proxy_stamp, slave_stamp, now;
    std::uint32_t accepted;
  };
  auto mark = [&] {
    const MasterState m = watch.Master();
    std::lock_guard<std::mutex> lock(last.mutex);
    return Mark{m.seq(),
                last.proxy_seq,
                last.slave_seq,
                watch.master_states.load(),
                m.stamp_ns(),
                last.proxy_stamp,
                last.slave_stamp,
                rt::MonotonicNs(),
                m.commands_accepted()};
  };
  auto rate = [](std::uint64_t seq0, std::uint64_t seq1, std::int64_t t0, std::int64_t t1) {
    return t1 > t0 ? static_cast<double>(seq1 - seq0) / (static_cast<double>(t1 - t0) * 1e-9) : 0.0;
  };
  constexpr int kWindows = 10;
  std::vector<double> master_hz, proxy_hz, slave_hz, accepted_hz, received_hz;
  Mark a = mark();
  for (int w = 0; w < kWindows; ++w) {
    SleepS(0.2);
    const Mark b = mark();
    master_hz.push_back(rate(a.master_seq, b.master_seq, a.master_stamp, b.master_stamp));
    proxy_hz.push_back(rate(a.proxy_seq, b.proxy_seq, a.proxy_stamp, b.proxy_stamp));
    slave_hz.push_back(rate(a.slave_seq, b.slave_seq, a.slave_stamp, b.slave_stamp));
    accepted_hz.push_back(rate(a.accepted, b.accepted, a.master_stamp, b.master_stamp));
    received_hz.push_back(rate(a.received, b.received, a.now, b.now));
    a = b;
  }
  proxy_reader.reset();
  slave_reader.reset();
  auto median = [](std::vector<double> v) {
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
  };
  std::printf(
      "secure loop rates, medians of %d windows of 0.2 s: master %.0f Hz, proxy %.0f Hz, "
      "slave %.0f Hz, commands accepted by the master %.0f Hz; master states received "
      "by the monitor %.0f Hz\n",
      kWindows, median(master_hz), median(proxy_hz), median(slave_hz), median(accepted_hz),
      median(received_hz));
  RecordProperty("master_hz_median", std::to_string(median(master_hz)));
  RecordProperty("proxy_hz_median", std::to_string(median(proxy_hz)));
  RecordProperty("slave_hz_median", std::to_string(median(slave_hz)));
  RecordProperty("accepted_hz_median", std::to_string(median(accepted_hz)));
  RecordProperty("received_hz_median", std::to_string(median(received_hz)));
  EXPECT_GT(median(master_hz), 300.0);
  EXPECT_GT(median(slave_hz), 300.0);
  EXPECT_GT(median(proxy_hz), 20.0);
  EXPECT_GT(median(accepted_hz), 20.0) << Logs();
  EXPECT_GT(median(received_hz), 20.0) << "the monitor receives the secured stream";
  for (auto& n : nodes_) EXPECT_TRUE(n->running()) << n->Log();
  EXPECT_NE(Logs().find("security on"), std::string::npos) << Logs();
}

TEST_F(SecurityTest, ForeignUnsecuredAndUnpermittedParticipantsDeliverNothing) {
  StartSecureSystem();
  dds::Participant monitor(Secure(keys_), "teleop_test_monitor",
                           dds::SecurityRole{dds::RoleKind::kMonitor, 0});
  Watch watch(monitor);
  ASSERT_TRUE(WaitCommanded(watch, 20.0)) << Logs();

  // Intruders: a proxy identity of another CA, and a participant without security. Each reads
  // and writes force commands with a source id of its own.
  const dds::SecurityRole proxy_role{dds::RoleKind::kProxy, 0};
  dds::Participant foreign(Secure((root_ / "foreign").string()), "teleop_proxy", proxy_role);
  dds::Participant plain(dds_, "teleop_proxy");
  Watch foreign_watch(foreign, true);
  Watch plain_watch(plain, true);
  auto foreign_writer = foreign.MakeWriter<ForceCommand>();
  auto plain_writer = plain.MakeWriter<ForceCommand>();
  // A valid identity without the permission: the cli may not write force commands.
  dds::Participant cli(Secure(keys_), "teleop_cli");
  EXPECT_THROW(cli.MakeWriter<ForceCommand>(), std::runtime_error);
  EXPECT_THROW(cli.MakeReader<MasterState>(), std::runtime_error);

  const std::uint32_t kForeignSource = 0xF0F0F0F0u, kPlainSource = 0x0A0A0A0Au;
  const MasterState before = watch.Master();
  const std::int64_t until = rt::MonotonicNs() + 2'000'000'000LL;
  for (std::uint64_t seq = 1; rt::MonotonicNs() < until; ++seq) {
    const MasterState m = watch.Master();
    foreign_writer->Write(Command(kForeignSource, seq, m));
    plain_writer->Write(Command(kPlainSource, seq, m));
    SleepS(0.001);
  }
  SleepS(0.2);
  const MasterState after = watch.Master();
  EXPECT_EQ(foreign_writer->MatchedReaders(), 0);
  EXPECT_EQ(plain_writer->MatchedReaders(), 0);
  EXPECT_EQ(foreign_watch.master_states + foreign_watch.proxy_states + foreign_watch.slave_states,
            0u);
  EXPECT_EQ(plain_watch.master_states + plain_watch.proxy_states + plain_watch.slave_states, 0u);
  EXPECT_FALSE(watch.SawSource(kForeignSource));
  EXPECT_FALSE(watch.SawSource(kPlainSource));
  // The master saw no foreign command (with the proxy alive, one would count as foreign), and it
  // kept rendering the proxy's commands. (rejected_stale is not compared: on the loaded machine
  // the proxy's own commands arrive stale now and then, 280 in 2 s seen.)
  EXPECT_EQ(after.rejected_foreign(), before.rejected_foreign());
  EXPECT_GT(after.commands_accepted(), before.commands_accepted() + 200);

  // Control: the same commands from a participant the keystore does grant force_command (a
  // second proxy identity) do arrive, and the master counts them as foreign. Without this, the
  // counters above could not have moved.
  dds::Participant granted(Secure(keys_), "teleop_proxy");
  auto granted_writer = granted.MakeWriter<ForceCommand>();
  const std::int64_t match_until = rt::MonotonicNs() + 10'000'000'000LL;
  while (granted_writer->MatchedReaders() < 2 && rt::MonotonicNs() < match_until) SleepS(0.01);
  const std::uint32_t kGrantedSource = 0x0B0B0B0Bu;
  const std::int64_t control_until = rt::MonotonicNs() + 1'000'000'000LL;
  for (std::uint64_t seq = 1; rt::MonotonicNs() < control_until; ++seq) {
    granted_writer->Write(Command(kGrantedSource, seq, watch.Master()));
    SleepS(0.001);
  }
  SleepS(0.2);
  EXPECT_TRUE(watch.SawSource(kGrantedSource));
  EXPECT_GT(watch.Master().rejected_foreign(), after.rejected_foreign()) << Logs();
  for (auto& n : nodes_) EXPECT_TRUE(n->running()) << n->Log();
}

TEST_F(SecurityTest, AValidIdentityWritingTopicsItHasNoPermissionForDeliversNothing) {
  StartSecureSystem();
  dds::Participant monitor(Secure(keys_), "teleop_test_monitor",
                           dds::SecurityRole{dds::RoleKind::kMonitor, 0});
  Watch watch(monitor);
  ASSERT_TRUE(WaitCommanded(watch, 20.0)) << Logs();

  // Through the project's Participant, the cli's own permissions refuse the writers locally.
  {
    dds::Participant cli(Secure(keys_), "teleop_cli");
    EXPECT_THROW(cli.MakeWriter<ForceCommand>(), std::runtime_error);
    EXPECT_THROW(cli.MakeWriter<MasterState>(), std::runtime_error);
  }
  // An attacker with the cli's identity (certificate and key of the keystore's CA) skips that
  // local check: it grants itself every topic in permissions signed by a CA of its own.
  const fs::path forged = root_ / "forged";
  fs::create_directories(forged);
  std::string grant = Slurp(fs::path(keys_) / "cli" / "permissions.xml");
  const std::size_t publish = grant.find("<publish>");
  ASSERT_NE(publish, std::string::npos) << grant;
  const std::size_t publish_end = grant.find("</publish>", publish);
  grant.replace(publish, publish_end - publish, "<publish><topics><topic>*</topic></topics>");
  ASSERT_NE(grant.find("CN=cli,O=teleop"), std::string::npos) << grant;
  dds::SignDocument((root_ / "foreign").string(), grant, (forged / "permissions.p7s").string());
  const dds::RoleFiles real = dds::KeystoreFiles(keys_, {dds::RoleKind::kCli, 0});
  const dds::RoleFiles other =
      dds::KeystoreFiles((root_ / "foreign").string(), {dds::RoleKind::kCli, 0});
  auto uri = [](const std::string& path) { return "file://" + path; };
  const std::string auth = "dds.sec.auth.builtin.PKI-DH.";
  const std::string access = "dds.sec.access.builtin.Access-Permissions.";
  std::unique_ptr<ForgedParticipant> intruder;
  ASSERT_NO_THROW(intruder = std::make_unique<ForgedParticipant>(
                      dds_,
                      std::vector<std::pair<std::string, std::string>>{
                          {"dds.sec.auth.plugin", "builtin.PKI-DH"},
                          {auth + "identity_ca", uri(real.ca_certificate)},
                          {auth + "identity_certificate", uri(real.certificate)},
                          {auth + "private_key", uri(real.private_key)},
                          {"dds.sec.access.plugin", "builtin.Access-Permissions"},
                          {access + "permissions_ca", uri(other.ca_certificate)},
                          {access + "governance", uri(other.governance)},
                          {access + "permissions", uri((forged / "permissions.p7s").string())},
                          {"dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC"},
                      }))
      << "a forged grant the attacker signed itself is accepted locally";

  // For 2 s it writes force commands to the master and master states to the proxy, with fresh
  // stamps and a source id of its own.
  const std::uint32_t kForgedSource = 0x0C0C0C0Cu;
  const MasterState before = watch.Master();
  std::uint64_t source_changes_before = 0;
  {
    std::lock_guard<std::mutex> lock(watch.mutex);
    source_changes_before = watch.master_source_changes;
  }
  const std::int64_t until = rt::MonotonicNs() + 2'000'000'000LL;
  for (std::uint64_t seq = 1; rt::MonotonicNs() < until; ++seq) {
    const MasterState m = watch.Master();
    intruder->Write(Command(kForgedSource, seq, m));
    MasterState fake = m;
    fake.source_id(kForgedSource);
    fake.seq(seq);
    fake.stamp_ns(rt::MonotonicNs());
    intruder->Write(fake);
    SleepS(0.001);
  }
  SleepS(0.2);
  const MasterState after = watch.Master();
  EXPECT_EQ(intruder->MatchedReaders(), 0);
  EXPECT_FALSE(watch.SawSource(kForgedSource));
  {
    std::lock_guard<std::mutex> lock(watch.mutex);
    EXPECT_EQ(watch.master_source_changes, source_changes_before);
  }
  EXPECT_NE(after.source_id(), kForgedSource);
  // The master counted no foreign command and kept rendering the proxy's.
  EXPECT_EQ(after.rejected_foreign(), before.rejected_foreign());
  EXPECT_GT(after.commands_accepted(), before.commands_accepted() + 200);
  EXPECT_EQ(after.status(), static_cast<std::uint8_t>(dds::MasterStatus::kCommanded));
  intruder.reset();

  // Control: the same hand-made participant with the proxy's genuine identity and permissions
  // (both CAs the keystore's) is matched and its commands arrive, counted as foreign by the
  // master. Without this, a participant that never discovered anyone would pass the above.
  const dds::RoleFiles proxy = dds::KeystoreFiles(keys_, {dds::RoleKind::kProxy, 0});
  auto control = std::make_unique<ForgedParticipant>(
      dds_,
      std::vector<std::pair<std::string, std::string>>{
          {"dds.sec.auth.plugin", "builtin.PKI-DH"},
          {auth + "identity_ca", uri(proxy.ca_certificate)},
          {auth + "identity_certificate", uri(proxy.certificate)},
          {auth + "private_key", uri(proxy.private_key)},
          {"dds.sec.access.plugin", "builtin.Access-Permissions"},
          {access + "permissions_ca", uri(proxy.ca_certificate)},
          {access + "governance", uri(proxy.governance)},
          {access + "permissions", uri(proxy.permissions)},
          {"dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC"},
      },
      false);
  const std::int64_t match_until = rt::MonotonicNs() + 10'000'000'000LL;
  while (control->MatchedReaders() < 2 && rt::MonotonicNs() < match_until) SleepS(0.01);
  EXPECT_GE(control->MatchedReaders(), 2);  // The master and the monitor.
  const std::uint32_t kControlSource = 0x0D0D0D0Du;
  const std::int64_t control_until = rt::MonotonicNs() + 1'000'000'000LL;
  for (std::uint64_t seq = 1; rt::MonotonicNs() < control_until; ++seq) {
    control->Write(Command(kControlSource, seq, watch.Master()));
    SleepS(0.001);
  }
  SleepS(0.2);
  EXPECT_TRUE(watch.SawSource(kControlSource));
  EXPECT_GT(watch.Master().rejected_foreign(), after.rejected_foreign()) << Logs();
  for (auto& n : nodes_) EXPECT_TRUE(n->running()) << n->Log();
}

TEST_F(SecurityTest, TamperedGovernanceRefusesToStart) {
  const fs::path file = fs::path(keys_) / "governance.p7s";
  std::string text = Slurp(file);
  const std::string from = "<allow_unauthenticated_participants>false";
  const std::size_t at = text.find(from);
  ASSERT_NE(at, std::string::npos);
  text.replace(at, from.size(), "<allow_unauthenticated_participants>true ");
  std::ofstream(file, std::ios::trunc) << text;
  ExpectRefused("proxy_node", keys_, file.string(), "signature does not verify");
}

TEST_F(SecurityTest, TamperedPermissionsRefuseToStart) {
  const fs::path file = fs::path(keys_) / "master" / "permissions.p7s";
  std::string text = Slurp(file);
  const std::size_t at = text.find("master/state");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, std::string("master/state").size(), "master/stata");
  std::ofstream(file, std::ios::trunc) << text;
  ExpectRefused("master_node", keys_, file.string(), "signature does not verify");
}

TEST_F(SecurityTest, PermissionsOfAnotherCaRefuseToStart) {
  const fs::path file = fs::path(keys_) / "proxy" / "permissions.p7s";
  fs::copy_file(root_ / "foreign" / "proxy" / "permissions.p7s", file,
                fs::copy_options::overwrite_existing);
  ExpectRefused("proxy_node", keys_, file.string(), "signature does not verify");
}

TEST_F(SecurityTest, ExpiredPermissionsRefuseToStart) {
  // Validly signed by the keystore's CA, but expired.
  const fs::path xml = fs::path(keys_) / "slave_1" / "permissions.xml";
  std::string text = Slurp(xml);
  const std::size_t begin = text.find("<not_after>");
  const std::size_t end = text.find("</not_after>");
  ASSERT_NE(begin, std::string::npos);
  text.replace(begin, end - begin, "<not_after>2020-01-01T00:00:00");
  const fs::path file = fs::path(keys_) / "slave_1" / "permissions.p7s";
  dds::SignDocument(keys_, text, file.string());
  ExpectRefused("slave_node", keys_, file.string(), "expired on 2020-01-01T00:00:00");
}

TEST_F(SecurityTest, MissingKeyRefusesToStart) {
  const fs::path file = fs::path(keys_) / "proxy" / "key.pem";
  fs::remove(file);
  ExpectRefused("proxy_node", keys_, file.string(), "missing");
}

TEST_F(SecurityTest, IdentityOfAnotherCaRefusesToStart) {
  const fs::path file = fs::path(keys_) / "master" / "cert.pem";
  fs::copy_file(root_ / "foreign" / "master" / "cert.pem", file,
                fs::copy_options::overwrite_existing);
  ExpectRefused("master_node", keys_, file.string(), "not issued by the keystore's CA");
}

TEST_F(SecurityTest, KeysCreateRefusesAnExistingDirectoryUnlessForced) {
  const std::string log = (root_ / "again.log").string();
  Process again(BinDir() + "/teleop", {"keys", "create", keys_}, log);
  ASSERT_TRUE(again.Wait(30.0));
  EXPECT_EQ(again.ExitCode(), 2);
  EXPECT_NE(again.Log().find("exists; pass --force"), std::string::npos) << again.Log();
  const std::string old_ca = Slurp(fs::path(keys_) / "ca_cert.pem");
  Process forced(BinDir() + "/teleop", {"keys", "create", keys_, "--force", "--slave-count", "3"},
                 (root_ / "forced.log").string());
  ASSERT_TRUE(forced.Wait(30.0));
  EXPECT_EQ(forced.ExitCode(), 0) << forced.Log();
  EXPECT_NE(Slurp(fs::path(keys_) / "ca_cert.pem"), old_ca);
  for (const char* role :
       {"master", "proxy", "cli", "launch", "monitor", "slave_1", "slave_2", "slave_3"}) {
    EXPECT_TRUE(fs::exists(fs::path(keys_) / role / "permissions.p7s")) << role;
    EXPECT_EQ(fs::status(fs::path(keys_) / role / "key.pem").permissions() & fs::perms::group_read,
              fs::perms::none)
        << role;
  }
  // Not a keystore: refused even with --force.
  fs::create_directories(root_ / "other");
  std::ofstream(root_ / "other" / "notes.txt") << "x";
  Process other(BinDir() + "/teleop", {"keys", "create", (root_ / "other").string(), "--force"},
                (root_ / "other.log").string());
  ASSERT_TRUE(other.Wait(30.0));
  EXPECT_EQ(other.ExitCode(), 2);
  EXPECT_NE(other.Log().find("is not a keystore"), std::string::npos) << other.Log();
  EXPECT_TRUE(fs::exists(root_ / "other" / "notes.txt"));
  Process bad(BinDir() + "/teleop", {"keys", "create", (root_ / "bad").string(), "--days", "0"},
              (root_ / "bad.log").string());
  ASSERT_TRUE(bad.Wait(30.0));
  EXPECT_EQ(bad.ExitCode(), 2);
  EXPECT_NE(bad.Log().find("--days: expected a number of days in (0, 36500], found 0"),
            std::string::npos)
      << bad.Log();
}

// ---- the keystore `teleop launch` keeps for a setup --------------------------------------------

TEST(DefaultKeystore, LivesUnderXdgStateHomeByDomainAndNamespace) {
  const char* saved = std::getenv("XDG_STATE_HOME");
  const std::string restore = saved ? saved : "";
  setenv("XDG_STATE_HOME", "/tmp/state", 1);
  EXPECT_EQ(dds::DefaultKeystoreDir(7, "lab/arm1"), "/tmp/state/teleop/keys/7-lab.arm1");
  EXPECT_EQ(dds::DefaultKeystoreDir(0, ""), "/tmp/state/teleop/keys/0");
  setenv("XDG_STATE_HOME", "relative/ignored", 1);  // The XDG rule: only an absolute path.
  const std::string home = std::getenv("HOME") ? std::getenv("HOME") : "";
  if (!home.empty()) {
    EXPECT_EQ(dds::DefaultKeystoreDir(3, "x"),
              (fs::path(home) / ".local/state/teleop/keys/3-x").lexically_normal().string());
  }
  if (saved) {
    setenv("XDG_STATE_HOME", restore.c_str(), 1);
  } else {
    unsetenv("XDG_STATE_HOME");
  }
}

TEST(DefaultKeystore, IsCreatedThenKeptThenCompletedWhenASlaveIsAdded) {
  const fs::path root = fs::path("/tmp") / ("teleop_prepare_" + std::to_string(getpid()));
  fs::remove_all(root);
  const std::string dir = (root / "keys").string();
  dds::KeystoreOptions options;
  options.slave_ids = {1, 2};
  options.domain = 12;
  options.name_space = "lab";
  using Action = dds::PreparedKeystore::Action;
  EXPECT_EQ(dds::PrepareKeystore(dir, options).action, Action::kCreated);
  const std::string ca = Slurp(fs::path(dir) / "ca_cert.pem");
  // The permissions are those of this setup only: its domain and its namespace.
  const std::string grant = Slurp(fs::path(dir) / "master" / "permissions.xml");
  EXPECT_NE(grant.find("<id>12</id>"), std::string::npos) << grant;
  EXPECT_NE(grant.find("<topic>rt/lab/teleop/master/state</topic>"), std::string::npos) << grant;
  EXPECT_EQ(grant.find("rt/*/teleop"), std::string::npos) << grant;

  EXPECT_EQ(dds::PrepareKeystore(dir, options).action, Action::kKept);
  EXPECT_EQ(Slurp(fs::path(dir) / "ca_cert.pem"), ca);

  options.slave_ids = {3};
  const dds::PreparedKeystore again = dds::PrepareKeystore(dir, options);
  EXPECT_EQ(again.action, Action::kRecreated);
  EXPECT_EQ(again.reason, "no slave_3");
  EXPECT_NE(Slurp(fs::path(dir) / "ca_cert.pem"), ca);
  for (const char* role : {"slave_1", "slave_2", "slave_3"}) {  // The slaves it had are kept.
    EXPECT_TRUE(fs::exists(fs::path(dir) / role / "permissions.p7s")) << role;
  }
  fs::remove_all(root);
}

// The link emulator's identity (docs/security.md, "Roles"): only in a keystore made for it; it
// may write every topic; with the topic relay every role is granted domain B as well, and a
// keystore without it is re-created, saying why.
TEST(DefaultKeystore, TheLinkIdentityAndDomainBComeOnlyWhenAskedFor) {
  const fs::path root = fs::path("/tmp") / ("teleop_prepare_link_" + std::to_string(getpid()));
  fs::remove_all(root);
  const std::string dir = (root / "keys").string();
  dds::KeystoreOptions options;
  options.domain = 12;
  using Action = dds::PreparedKeystore::Action;
  EXPECT_EQ(dds::PrepareKeystore(dir, options).action, Action::kCreated);
  EXPECT_FALSE(fs::exists(fs::path(dir) / "link")) << "a link identity nobody asked for";
  EXPECT_THROW(dds::CheckKeystore(dir, {dds::RoleKind::kProxy, 0}, 13), dds::DomainNotGrantedError);

  options.link = true;
  const dds::PreparedKeystore with_link = dds::PrepareKeystore(dir, options);
  EXPECT_EQ(with_link.action, Action::kRecreated);
  EXPECT_EQ(with_link.reason, "no link");
  const std::string grant = Slurp(fs::path(dir) / "link" / "permissions.xml");
  const std::size_t publish = grant.find("<publish>");
  const std::size_t subscribe = grant.find("<subscribe>");
  ASSERT_NE(publish, std::string::npos) << grant;
  ASSERT_NE(subscribe, std::string::npos) << grant;
  for (int i = 0; i <= static_cast<int>(dds::TopicId::kOperatorInput); ++i) {
    const std::string topic =
        std::string("<topic>rt/teleop/") + dds::TopicSuffix(static_cast<dds::TopicId>(i));
    const std::size_t written = grant.find(topic, publish);
    EXPECT_LT(written, subscribe) << "the link may not write " << topic << "\n" << grant;
    EXPECT_NE(grant.find(topic, subscribe), std::string::npos) << topic;
  }
  // The cli writes link commands and reads the state that confirms them; nothing else.
  const std::string cli = Slurp(fs::path(dir) / "cli" / "permissions.xml");
  const std::size_t cli_subscribe = cli.find("<subscribe>");
  ASSERT_NE(cli_subscribe, std::string::npos) << cli;
  EXPECT_NE(cli.find("<topic>rt/teleop/link/command</topic>"), std::string::npos) << cli;
  EXPECT_NE(cli.find("<topic>rt/teleop/link/state</topic>", cli_subscribe), std::string::npos);
  EXPECT_EQ(cli.find("<topic>rt/teleop/master/state</topic>", cli_subscribe), std::string::npos);

  options.link_domain = 13;
  const dds::PreparedKeystore with_b = dds::PrepareKeystore(dir, options);
  EXPECT_EQ(with_b.action, Action::kRecreated);
  EXPECT_EQ(with_b.reason, "domain 13 (link.domain) not granted");
  for (const dds::SecurityRole role :
       {dds::SecurityRole{dds::RoleKind::kProxy, 0}, dds::SecurityRole{dds::RoleKind::kSlave, 1},
        dds::SecurityRole{dds::RoleKind::kLink, 0}}) {
    EXPECT_NO_THROW(dds::CheckKeystore(dir, role, 12)) << role.Name();
    EXPECT_NO_THROW(dds::CheckKeystore(dir, role, 13)) << role.Name();
    EXPECT_THROW(dds::CheckKeystore(dir, role, 14), dds::DomainNotGrantedError) << role.Name();
  }
  EXPECT_NE(Slurp(fs::path(dir) / "governance.xml").find("<id>12</id><id>13</id>"),
            std::string::npos);
  EXPECT_EQ(dds::PrepareKeystore(dir, options).action, Action::kKept);

  // Domain B without the link identity, or equal to domain A, is refused naming the option.
  dds::KeystoreOptions bad = options;
  bad.link = false;
  try {
    dds::CreateKeystore((root / "bad").string(), bad);
    ADD_FAILURE() << "accepted --link-domain without --link";
  } catch (const dds::SecurityError& error) {
    EXPECT_NE(std::string(error.what())
                  .find("--link-domain: expected a domain in [0, 232] other "
                        "than --domain, with --domain and --link, found 13"),
              std::string::npos)
        << error.what();
  }
  fs::remove_all(root);
}

TEST(DefaultKeystore, ATamperedOrForeignDirectoryIsReportedNeverReplaced) {
  const fs::path root = fs::path("/tmp") / ("teleop_prepare_bad_" + std::to_string(getpid()));
  fs::remove_all(root);
  const std::string dir = (root / "keys").string();
  dds::KeystoreOptions options;
  options.domain = 5;
  dds::PrepareKeystore(dir, options);
  const fs::path file = fs::path(dir) / "proxy" / "permissions.p7s";
  std::string text = Slurp(file);
  const std::size_t at = text.find("force_command");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 5, "FORCE");
  std::ofstream(file, std::ios::trunc) << text;
  const std::string ca = Slurp(fs::path(dir) / "ca_cert.pem");
  try {
    dds::PrepareKeystore(dir, options);
    ADD_FAILURE() << "a tampered keystore was accepted";
  } catch (const dds::SecurityError& e) {
    EXPECT_NE(std::string(e.what()).find(file.string() + ": signature does not verify"),
              std::string::npos)
        << e.what();
  }
  EXPECT_EQ(Slurp(fs::path(dir) / "ca_cert.pem"), ca);
  EXPECT_NE(Slurp(file).find("FORCE"), std::string::npos);

  const fs::path other = root / "other";
  fs::create_directories(other);
  std::ofstream(other / "notes.txt") << "x";
  EXPECT_THROW(dds::PrepareKeystore(other.string(), options), dds::SecurityError);
  EXPECT_TRUE(fs::exists(other / "notes.txt"));
  fs::remove_all(root);
}

TEST(DefaultKeystore, ALaunchRefusesItsTamperedKeystoreNamingTheFile) {
  const fs::path root = fs::path("/tmp") / ("teleop_launch_bad_" + std::to_string(getpid()));
  fs::remove_all(root);
  fs::create_directories(root);
  setenv("XDG_STATE_HOME", root.c_str(), 1);
  const int domain = 30 + static_cast<int>(getpid() % 190);
  const std::string name_space = "bad" + std::to_string(getpid());
  const std::string dir = dds::DefaultKeystoreDir(domain, name_space);
  dds::KeystoreOptions options;
  options.domain = domain;
  options.name_space = name_space;
  dds::PrepareKeystore(dir, options);
  const fs::path file = fs::path(dir) / "master" / "permissions.p7s";
  std::string text = Slurp(file);
  text.replace(text.find("master/state"), 6, "MASTER");
  std::ofstream(file, std::ios::trunc) << text;
  const std::string config =
      WriteTempFile("launch_bad_" + std::to_string(getpid()) + ".yaml",
                    "dds: {domain: " + std::to_string(domain) + ", namespace: " + name_space +
                        "}\n"
                        "slaves:\n  - {id: 1}\n");
  Process launch(BinDir() + "/teleop", {"launch", config, "--duration", "5"},
                 (root / "launch.log").string());
  ASSERT_TRUE(launch.Wait(20.0)) << launch.Log();
  EXPECT_NE(launch.ExitCode(), 0) << launch.Log();
  EXPECT_NE(launch.Log().find(file.string() + ": signature does not verify"), std::string::npos)
      << launch.Log();
  EXPECT_NE(launch.Log().find("remove " + dir), std::string::npos) << launch.Log();
  EXPECT_EQ(launch.Log().find("slave_node"), std::string::npos) << "nodes were started\n"
                                                                << launch.Log();
  unsetenv("XDG_STATE_HOME");
  fs::remove_all(root);
}

}  // namespace
}  // namespace teleop::testing
