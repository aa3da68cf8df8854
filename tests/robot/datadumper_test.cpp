// yarpdatadumper's folder layout (robot/datadumper.h): the bytes written, reading them back, the
// messages for bad folders, and the yarp backend recording a session against the emulator.
#include "robot/datadumper.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <thread>

#include "engine/kinematic_backend.h"
#include "robot/head_emulator.h"
#include "robot/name_server.h"
#include "robot/yarp_backend.h"
#include "tests/scratch_dir.h"

namespace vorbench::robot {
namespace {

namespace fs = std::filesystem;

class DumperTest : public test::ScratchDirTest {
 protected:
  std::string error_of(const fs::path& folder) {
    try {
      read_dumper_folder(folder.string());
    } catch (const DumperError& e) {
      return e.what();
    }
    return "";
  }
};

TEST_F(DumperTest, WritesTheDumperLinesAndReadsThemBack) {
  const fs::path folder = root() / "icub" / "head" / "state_o";
  {
    DumperWriter w(root().string(), "/icub/head/state:o", DumperStamp::kTxRx);
    EXPECT_EQ(w.dir(), folder.string());
    w.write(7, 1234.5, 1234.503, {Value::float64(1.5), Value::float64(-2.0), Value::int32(3)});
    w.write(8, 1234.51, 1234.5131,
            {Value::of_list({Value::vocab("vmos")}), Value::of_doubles({0.25, 0.0})});
    // Until it is closed the data is in data.log.partial only.
    EXPECT_FALSE(fs::exists(folder / "data.log"));
    EXPECT_TRUE(fs::exists(folder / "data.log.partial"));
  }
  EXPECT_EQ(slurp((folder / "data.log").string()),
            "7 1234.500000 1234.503000 1.5 -2.0 3\n"
            "8 1234.510000 1234.513100 ([vmos]) (0.25 0.0)\n");
  const std::string info = slurp((folder / "info.log").string());
  EXPECT_EQ(info.rfind("Type: Bottle;\nStamp: tx+rx;\n[", 0), 0u) << info;
  EXPECT_NE(info.find("] /icub/head/state:o [connected]\n["), std::string::npos) << info;
  EXPECT_NE(info.find("] /icub/head/state:o [disconnected]\n"), std::string::npos) << info;

  const DumperLog log = read_dumper_folder(folder.string());
  EXPECT_EQ(log.type, "Bottle");
  EXPECT_EQ(log.stamp, DumperStamp::kTxRx);
  ASSERT_EQ(log.sources.size(), 1u);
  EXPECT_EQ(log.sources[0], "/icub/head/state:o");
  ASSERT_EQ(log.entries.size(), 2u);
  EXPECT_EQ(log.entries[0].packet_id, 7);
  EXPECT_DOUBLE_EQ(log.entries[0].tx_s, 1234.5);
  EXPECT_DOUBLE_EQ(log.entries[0].rx_s, 1234.503);
  EXPECT_EQ(log.entries[0].content,
            (List{Value::float64(1.5), Value::float64(-2.0), Value::int32(3)}));
  EXPECT_TRUE(log.entries[1].content[0].list[0].is_vocab("vmos"));
  EXPECT_EQ(find_dumper_folders(root().string()), std::vector<std::string>{folder.string()});
}

TEST_F(DumperTest, ReadsTheLayoutYarpsOwnDumperWrites) {
  // As yarpdatadumper --txTime writes it (one stamp, fixed with 6 decimals, YARP's own text).
  const fs::path folder = root() / "dump";
  fs::create_directories(folder);
  std::ofstream(folder / "info.log") << "Type: Bottle;\nStamp: tx;\n"
                                        "[1700000000.100000] /icubSim/head/state:o [connected]\n";
  std::ofstream(folder / "data.log") << "0 1700000000.110000 -10.0 0.0 5.5 0.0 1.0 0.0\n"
                                        "1 1700000000.120000 -10.0 0.0 5.6 0.0 1.0 0.0\n";
  const DumperLog log = read_dumper_folder(folder.string());
  EXPECT_EQ(log.stamp, DumperStamp::kTx);
  EXPECT_EQ(log.sources.at(0), "/icubSim/head/state:o");
  ASSERT_EQ(log.entries.size(), 2u);
  EXPECT_DOUBLE_EQ(log.entries[1].tx_s, 1700000000.12);
  EXPECT_TRUE(std::isnan(log.entries[1].rx_s));
  EXPECT_DOUBLE_EQ(log.entries[1].content[2].as_double("x"), 5.6);
}

TEST_F(DumperTest, BadFoldersNameTheFileAndLine) {
  const fs::path folder = root() / "bad";
  fs::create_directories(folder);
  EXPECT_NE(error_of(folder).find((folder / "info.log").string() + ": missing"), std::string::npos);
  std::ofstream(folder / "info.log") << "Type: Image;\nStamp: rx;\n";
  EXPECT_NE(error_of(folder).find("only Bottle recordings"), std::string::npos);
  std::ofstream(folder / "info.log") << "Type: Bottle;\nStamp: sometimes;\n";
  EXPECT_NE(error_of(folder).find((folder / "info.log").string() + ":2: Stamp is 'sometimes'"),
            std::string::npos);
  std::ofstream(folder / "info.log") << "Type: Bottle;\nStamp: tx+rx;\n";
  std::ofstream(folder / "data.log") << "0 1.0 1.1 2.0\n1 1.5 1.6 (unclosed\n";
  EXPECT_NE(error_of(folder).find((folder / "data.log").string() + ":2: bottle content"),
            std::string::npos)
      << error_of(folder);
  std::ofstream(folder / "data.log") << "0 1.0 1.1 2.0\nx 1.5 1.6 2.0\n";
  EXPECT_NE(error_of(folder).find("data.log:2: packet id 'x'"), std::string::npos);
  std::ofstream(folder / "data.log") << "0 1.0 1.1 2.0\n1 1.5 inf 2.0\n";
  EXPECT_NE(error_of(folder).find("data.log:2: time stamp 'inf'"), std::string::npos);
  std::ofstream(folder / "data.log") << "0 1.0 1.1 2.0\n1 1.5";
  EXPECT_NE(error_of(folder).find("data.log:2: truncated"), std::string::npos);
  std::ofstream(folder / "data.log") << "";
  EXPECT_NE(error_of(folder).find("no messages recorded"), std::string::npos);
}

TEST_F(DumperTest, TheYarpBackendRecordsItsSessionInTheDumperLayout) {
  NameServer ns("127.0.0.1", 0);
  KinematicBackend head;
  HeadEmulatorOptions eo;
  eo.name_server = ns.address();
  eo.velocity_timeout_ms = 10000.0;
  HeadEmulator emulator(head, eo);
  emulator.start();
  {
    YarpBackendOptions bo;
    bo.server = ns.address().to_string();
    bo.homing_speed_deg_s = 100.0;
    bo.record_dir = root().string();
    YarpBackend backend(bo);
    HeadMotion motion;
    motion.sines.front().peak_velocity_deg_s = 10.0;
    backend.start(motion);
    EyeVelocityCommand c;
    c.version_deg_s = 5.0;
    for (int i = 0; i < 30; ++i) backend.step(c, 0.01);
    backend.stop();
  }
  const DumperLog state = read_dumper_folder((root() / "icub/head/state_o").string());
  EXPECT_EQ(state.stamp, DumperStamp::kTxRx);
  EXPECT_EQ(state.sources.at(0), "/icub/head/state:o");
  ASSERT_GT(state.entries.size(), 10u);
  for (std::size_t i = 0; i < state.entries.size(); ++i) {
    const DumperEntry& e = state.entries[i];
    ASSERT_EQ(e.content.size(), 6u) << "line " << e.line;
    for (const Value& v : e.content) EXPECT_TRUE(v.is_number());
    if (i > 0) {
      EXPECT_GT(e.tx_s, state.entries[i - 1].tx_s) << "line " << e.line;
    }
  }
  const DumperLog commands = read_dumper_folder((root() / "vorbench/head/command_o").string());
  EXPECT_EQ(commands.sources.at(0), "/vorbench/head/command:o");
  ASSERT_GE(commands.entries.size(), 30u);
  // The run's commands: the eyes' version at 5 deg/s (the homing moves are position moves).
  int version_commands = 0;
  for (const DumperEntry& e : commands.entries) {
    ASSERT_EQ(e.content.size(), 2u);
    EXPECT_TRUE(e.content[0].list.at(0).is_vocab("vmos"));
    version_commands += e.content[1].list.at(4).as_double("version") == 5.0;
  }
  EXPECT_EQ(version_commands, 30);
  const DumperLog imu = read_dumper_folder((root() / "icub/head/inertials/measures_o").string());
  EXPECT_GT(imu.entries.size(), 5u);
}

}  // namespace
}  // namespace vorbench::robot
