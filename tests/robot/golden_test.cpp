// `vorbench serve` and the readers against captures of the real YARP 3.12.3 (tests/robot/golden/,
// README there): every request of the rpc transcript replayed against the emulator with the
// reply's structure compared (values and time stamps aside), the port admin of port_admin.txt,
// and the captured streams and yarpdatadumper folders parsed by the readers the backend uses.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <sstream>
#include <thread>

#include "engine/kinematic_backend.h"
#include "robot/carrier.h"
#include "robot/datadumper.h"
#include "robot/head_emulator.h"
#include "robot/imu_message.h"
#include "robot/name_server.h"
#include "robot/port_reader.h"
#include "robot/state_message.h"

namespace vorbench::robot {
namespace {

using namespace std::chrono_literals;

const std::string kGolden = std::string(VORBENCH_SOURCE_DIR) + "/tests/robot/golden/";

std::vector<std::string> lines_of(const std::string& file) {
  std::ifstream in(kGolden + file);
  EXPECT_TRUE(in) << kGolden + file;
  std::vector<std::string> out;
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

// Structure: the same vocabs and strings, numbers of the same kind (int or float), lists of
// the same length and structure. With `bools`, [ok] and [fail] are the same kind (a validity).
bool same_structure(const Value& a, const Value& b, bool bools, std::string* where) {
  auto kind = [](const Value& v) {
    if (v.is_int()) return 1;
    if (v.type == ValueType::kFloat64) return 2;
    if (v.type == ValueType::kVocab) return 3;
    if (v.is_string()) return 4;
    if (v.is_list()) return 5;
    return 6;
  };
  if (kind(a) != kind(b)) {
    *where = to_text({a}) + " vs " + to_text({b});
    return false;
  }
  if (a.type == ValueType::kVocab) {
    const bool validity = bools && (a.is_vocab("ok") || a.is_vocab("fail")) &&
                          (b.is_vocab("ok") || b.is_vocab("fail"));
    if (!validity && a.integer != b.integer) {
      *where = to_text({a}) + " vs " + to_text({b});
      return false;
    }
  }
  if (a.is_string() && a.bytes != b.bytes) {
    *where = to_text({a}) + " vs " + to_text({b});
    return false;
  }
  if (a.is_list()) {
    if (a.list.size() != b.list.size()) {
      *where = to_text({a}) + " vs " + to_text({b});
      return false;
    }
    for (std::size_t i = 0; i < a.list.size(); ++i) {
      if (!same_structure(a.list[i], b.list[i], bools, where)) return false;
    }
  }
  return true;
}

bool same_structure(const List& a, const List& b, bool bools, std::string* where) {
  return same_structure(Value::of_list(a), Value::of_list(b), bools, where);
}

Contact find(const NameServer& ns, const std::string& name) {
  const auto c = NameClient(ns.address()).query(name);
  if (!c) throw std::runtime_error(name + " not registered");
  return *c;
}

struct Served {
  NameServer ns{"127.0.0.1", 0};
  KinematicBackend head;
  std::unique_ptr<HeadEmulator> emulator;
  Served() {
    HeadEmulatorOptions o;
    o.name_server = ns.address();
    emulator = std::make_unique<HeadEmulator>(head, o);
    emulator->start();
  }
};

TEST(Golden, EveryRequestOfTheRealTranscriptGetsAReplyOfTheSameStructure) {
  Served served;
  Connection rpc =
      Connection::open(find(served.ns, "/icub/head/rpc:i").address(), "/golden", true, 2.0);
  const std::vector<std::string> lines = lines_of("rpc_transcript.txt");
  int pairs = 0;
  for (std::size_t i = 0; i + 1 < lines.size(); ++i) {
    if (lines[i].rfind("> ", 0) != 0) continue;
    ASSERT_EQ(lines[i + 1].rfind("< ", 0), 0u) << "line " << i + 2;
    // YARP packs a vocab's first four characters ([nonexistent] is [none]); vorbench's text
    // parser refuses longer ones, so the request is shortened as YARP would send it.
    std::string text = lines[i].substr(2);
    if (text == "[get] [nonexistent]") text = "[get] [none]";
    const List request = parse_text(text);
    const List golden = parse_text(lines[i + 1].substr(2));
    const List reply = rpc.rpc(request);
    std::string where;
    EXPECT_TRUE(same_structure(golden, reply, false, &where))
        << "request '" << lines[i].substr(2) << "': YARP answered '" << lines[i + 1].substr(2)
        << "', serve '" << to_text(reply) << "' (" << where << ")";
    ++pairs;
  }
  EXPECT_EQ(pairs, 35);  // every request of the transcript
}

TEST(Golden, DoneIsFalseUntilTheJointIsThere) {
  Served served;
  Connection rpc =
      Connection::open(find(served.ns, "/icub/head/rpc:i").address(), "/golden", true, 2.0);
  auto ask = [&](const std::string& text) { return rpc.rpc(parse_text(text)); };
  ask("[set] [vel] 4 50.0");
  ASSERT_TRUE(ask("[set] [pos] 4 10.0")[0].is_vocab("ok"));
  EXPECT_EQ(ask("[get] [don] 4")[2].integer, 0);  // as YARP: 0 right after the request
  bool done = false;
  for (int i = 0; i < 200 && !done; ++i) {
    std::this_thread::sleep_for(10ms);
    done = ask("[get] [don] 4")[2].integer == 1;
  }
  EXPECT_TRUE(done);
  EXPECT_NEAR(served.emulator->joint_positions()[kEyesVersion], 10.0, 0.1);
}

TEST(Golden, StateExtHasYarpsFieldsOrderAndTypes) {
  Served served;
  std::mutex mutex;
  std::optional<List> got;
  PortReader reader(
      find(served.ns, "/icub/head/stateExt:o").address(), "/golden/stateExt:i",
      [&](const Message& m, PortReader::Clock::time_point) {
        std::lock_guard<std::mutex> lock(mutex);
        got = decode_bottle(m.body);
      },
      2.0);
  for (int i = 0; i < 100; ++i) {
    std::this_thread::sleep_for(10ms);
    std::lock_guard<std::mutex> lock(mutex);
    if (got) break;
  }
  std::lock_guard<std::mutex> lock(mutex);
  ASSERT_TRUE(got);
  // `yarp read ... envelope` lines: seq, time, then the message.
  List golden = parse_text(lines_of("stream_stateExt_o.txt").front());
  golden.erase(golden.begin(), golden.begin() + 2);
  std::string where;
  EXPECT_TRUE(same_structure(golden, *got, true, &where)) << where << "\n" << to_text(*got);
}

TEST(Golden, TheCapturedStreamsParse) {
  for (const std::string& line : lines_of("stream_state_o.txt")) {
    List l = parse_text(line);
    ASSERT_TRUE(l[0].is_int() && l[1].type == ValueType::kFloat64) << line;
    l.erase(l.begin(), l.begin() + 2);
    const auto q = parse_state(l);
    ASSERT_TRUE(q) << line;
    EXPECT_DOUBLE_EQ((*q)[kEyesVersion], 10.0);
  }
  for (const std::string& line : lines_of("stream_stateExt_o.txt")) {
    List l = parse_text(line);
    l.erase(l.begin(), l.begin() + 2);
    const auto s = parse_state_ext(l);
    ASSERT_TRUE(s) << line;
    EXPECT_DOUBLE_EQ(s->position_deg[kEyesVersion], 10.0);
    // The fake board's velocities: 0.0 marked valid while the joint has moved to 10 deg.
    EXPECT_TRUE(s->velocity_valid);
    for (double v : s->velocity_deg_s) EXPECT_EQ(v, 0.0);
    for (std::int32_t m : s->control_modes) EXPECT_EQ(m, kModePosition);  // 7565168
  }
  double previous = -1;
  for (const std::string& line : lines_of("stream_inertials_measures_o.txt")) {
    List l = parse_text(line);
    l.erase(l.begin(), l.begin() + 2);
    std::string why;
    const auto gyro = imu_gyro_deg_s(l, &why);
    ASSERT_TRUE(gyro) << why << ": " << line;
    // fakeIMU's gyro: a ramp, one more on each axis per message.
    EXPECT_EQ((*gyro)[0], (*gyro)[2]);
    if (previous >= 0) {
      EXPECT_EQ((*gyro)[0], previous + 1);
    }
    previous = (*gyro)[0];
  }
}

TEST(Golden, TheDefaultFlagDumperSaysRxButCarriesTheSendersStamps) {
  const DumperLog log = read_dumper_folder(kGolden + "dumper/default_flags_state");
  EXPECT_EQ(log.stamp, DumperStamp::kRx);
  ASSERT_GT(log.entries.size(), 500u);
  // The first message was sent before the dumper's connection line: its stamp is the sender's.
  std::ifstream info(kGolden + "dumper/default_flags_state/info.log");
  std::string text((std::istreambuf_iterator<char>(info)), {});
  const double connected = std::stod(text.substr(text.find('[') + 1));
  EXPECT_LT(log.entries.front().rx_s, connected);
  // One stamp per line, at the board's 10 ms period; neck_yaw swings about +-4.9 deg.
  double lo = 1e9, hi = -1e9;
  for (std::size_t i = 1; i < log.entries.size(); ++i) {
    EXPECT_TRUE(std::isnan(log.entries[i].tx_s));
    EXPECT_NEAR(log.entries[i].rx_s - log.entries[i - 1].rx_s, 0.01, 0.005);
    const auto q = parse_state(log.entries[i].content);
    ASSERT_TRUE(q);
    lo = std::min(lo, (*q)[kNeckYaw]);
    hi = std::max(hi, (*q)[kNeckYaw]);
  }
  EXPECT_GT(hi - lo, 8.0);
}

TEST(Golden, TheTxRxDumperFoldersParse) {
  const DumperLog state = read_dumper_folder(kGolden + "dumper/txrx_state_and_imu/state");
  const DumperLog imu = read_dumper_folder(kGolden + "dumper/txrx_state_and_imu/imu");
  EXPECT_EQ(state.stamp, DumperStamp::kTxRx);
  ASSERT_GT(state.entries.size(), 500u);
  ASSERT_GT(imu.entries.size(), 500u);
  for (const DumperEntry& e : state.entries) {
    EXPECT_LE(e.tx_s, e.rx_s);  // the sender's time before the recorder's
    EXPECT_TRUE(parse_state(e.content)) << "line " << e.line;
  }
  for (const DumperEntry& e : imu.entries) {
    std::string why;
    EXPECT_TRUE(imu_gyro_deg_s(e.content, &why)) << "line " << e.line << ": " << why;
  }
}

// A port of our own that counts what it receives (the `/rdd` of port_admin.txt).
struct Sink {
  std::atomic<int> messages{0};
  PortServer port;
  explicit Sink(const NameServer& ns)
      : port(
            [] {
              PortServerOptions o;
              o.name = "/rdd";
              return o;
            }(),
            [this](const List&, const Message&) {
              ++messages;
              return List{};
            }) {
    port.start();
    NameClient(ns.address()).register_port("/rdd", "127.0.0.1", port.port());
  }
};

// An admin message to a port and its reply (what `yarp disconnect` and `yarp connect` send).
List admin(const Contact& port, const List& request) {
  Connection a = Connection::open(port.address(), "/admin", true, 2.0);
  a.send('a', encode_bottle(request));
  std::string read_ahead;
  SocketSource reply_bytes(a.socket(), read_ahead);
  const List reply = decode_bottle(reply_bytes);
  a.expect_ack();
  return reply;
}

std::string line_of(Socket& s) {
  std::string l;
  char c = 0;
  while (c != '\n') {
    s.read_exact(&c, 1);
    l += c;
  }
  while (!l.empty() && (l.back() == '\n' || l.back() == '\r')) l.pop_back();
  return l;
}

TEST(Golden, PortAdminExistsPingDisconnectAsYarpDoes) {
  Served served;
  const std::vector<std::string> golden = lines_of("port_admin.txt");
  ASSERT_GE(golden.size(), 8u);
  const Contact state = find(served.ns, "/icub/head/state:o");
  // `yarp exists`: registered, and a connection to it is answered.
  { Connection probe = Connection::open(state.address(), "/exists", true, 2.0); }
  // `yarp ping`: the text_ack carrier and `*`; the lines as YARP's (its port number aside). The
  // probe's connection above ends asynchronously (its reader sees the close when it next runs,
  // late on a loaded machine): until then `*` lists it, so the ping is repeated until it is gone.
  for (int attempt = 0;; ++attempt) {
    Socket s = Socket::connect(state.address(), 2.0);
    s.write_all("CONNACK <ping>\r\n");
    EXPECT_EQ(line_of(s), "Welcome <ping>");
    s.write_all("*\r\n");
    std::vector<std::string> got;
    for (std::string l = line_of(s); l != "<ACK>"; l = line_of(s)) got.push_back(l);
    if (got.size() != 3u && attempt < 100) {
      s.write_all("q\r\n");
      std::this_thread::sleep_for(20ms);
      continue;
    }
    std::string listing;
    for (const auto& l : got) listing += l + " | ";
    ASSERT_EQ(got.size(), 3u) << listing;
    const std::string port = std::to_string(state.port);
    std::string yarp_this = golden[1];
    yarp_this.replace(yarp_this.find("10007"), 5, port);
    EXPECT_EQ(got[0], yarp_this);
    EXPECT_EQ(got[1], golden[2]);
    EXPECT_EQ(got[2], golden[3]);
    s.write_all("q\r\n");
    break;
  }
  // A reader, connected as `yarp connect /icub/head/state:o /rdd` does.
  Sink sink(served.ns);
  List added = admin(state, {Value::vocab("add"), Value::string("/rdd")});
  ASSERT_EQ(added[0].integer, 0) << to_text(added);
  for (int i = 0; i < 200 && sink.messages < 5; ++i) std::this_thread::sleep_for(5ms);
  ASSERT_GE(sink.messages, 5);
  // `yarp disconnect`: first the connection is looked up, then removed.
  const List found =
      admin(state, {Value::vocab("list"), Value::vocab("out"), Value::string("/rdd")});
  ASSERT_EQ(found.size(), 3u) << to_text(found);
  EXPECT_EQ(found[2].list[1].bytes, "tcp");  // "... using carrier tcp"
  const List removed = admin(state, {Value::vocab("del"), Value::string("/rdd")});
  EXPECT_EQ(removed[0].integer, 0);
  EXPECT_NE(golden[6].find(removed[1].bytes), std::string::npos)
      << golden[6] << " vs " << removed[1].bytes;
  std::this_thread::sleep_for(100ms);
  const int after = sink.messages;
  std::this_thread::sleep_for(300ms);
  EXPECT_EQ(sink.messages, after);  // the stream stopped
  // Carriers that are not implemented are refused, not served as tcp.
  for (const char* carrier : {"udp", "mcast", "text", "shmem"}) {
    const List r =
        admin(state, {Value::vocab("add"), Value::string(std::string(carrier) + "://rdd")});
    EXPECT_EQ(r[0].integer, -1) << carrier;
    EXPECT_NE(r[1].bytes.find("not supported"), std::string::npos) << to_text(r);
  }
  std::this_thread::sleep_for(200ms);
  EXPECT_EQ(sink.messages, after);
}

}  // namespace
}  // namespace vorbench::robot
