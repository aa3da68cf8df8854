// A GoogleTest fixture with a fresh scratch folder per test (removed afterwards) and the file
// helpers tests of file formats need.
#pragma once

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

namespace vorbench::test {

class ScratchDirTest : public ::testing::Test {
 public:
  void SetUp() override {
    root_ = std::filesystem::temp_directory_path() /
            ("vorbench_" + std::to_string(::getpid()) + "_" +
             ::testing::UnitTest::GetInstance()->current_test_info()->test_suite_name() + "_" +
             ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(root_);
    std::filesystem::create_directories(root_);
  }
  void TearDown() override { std::filesystem::remove_all(root_); }

  // A path inside the scratch folder.
  std::string dir(const std::string& name) const { return (root_ / name).string(); }
  const std::filesystem::path& root() const { return root_; }

  static std::string slurp(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  }
  // TEXT's lines split at ',' (a trailing ',' gives an empty last field).
  static std::vector<std::vector<std::string>> csv_rows(const std::string& text) {
    std::vector<std::vector<std::string>> rows;
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);) {
      std::vector<std::string> fields;
      std::istringstream l(line);
      for (std::string f; std::getline(l, f, ',');) fields.push_back(f);
      if (!line.empty() && line.back() == ',') fields.emplace_back();
      rows.push_back(fields);
    }
    return rows;
  }
  static void rewrite(const std::string& path, const std::string& text) {
    std::ofstream(path, std::ios::binary | std::ios::trunc) << text;
  }
  // Runs `'BINARY' ARGS` with its stdout and stderr into the scratch folder's log.txt; returns
  // its exit code (-1: it did not exit by itself).
  int run_logged(const std::string& binary, const std::string& args) const {
    const std::string cmd = "'" + binary + "' " + args + " > '" + dir("log.txt") + "' 2>&1";
    const int status = std::system(cmd.c_str());
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }

 private:
  std::filesystem::path root_;
};

}  // namespace vorbench::test
