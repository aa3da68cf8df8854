// The olive's teaching input against its definition (paper §II.B): each IO cell of a group
// receives an input spike in a step when the group's normalised error eps exceeds a uniform eta,
// i.e. with probability eps, independently of the other cells.
#include "engine/io_teacher.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace vorbench {
namespace {

// 5 binomial standard deviations of a count of n trials of probability p.
double tolerance(double n, double p) { return 5.0 * std::sqrt(n * p * (1.0 - p)) + 1.0; }

TEST(IoTeacher, EachGroupReceivesInputsAtItsNormalisedError) {
  IoTeacher teacher(100, Rng(9));
  const int calls = 20000;
  long long ag = 0, ant = 0, cell0_and_cell1 = 0;
  std::vector<int> cells;
  for (int k = 0; k < calls; ++k) {
    cells.clear();
    teacher.spikes(0.2, 0.05, &cells);
    bool c0 = false, c1 = false;
    for (int i : cells) {
      (i < 100 ? ag : ant) += 1;
      c0 |= i == 0;
      c1 |= i == 1;
    }
    cell0_and_cell1 += c0 && c1;
  }
  EXPECT_NEAR(ag, 100.0 * calls * 0.2, tolerance(100.0 * calls, 0.2));
  EXPECT_NEAR(ant, 100.0 * calls * 0.05, tolerance(100.0 * calls, 0.05));
  EXPECT_NEAR(cell0_and_cell1, calls * 0.04, tolerance(calls, 0.04));  // independent cells
}

TEST(IoTeacher, NoErrorNoInputSaturatedErrorEveryCell) {
  IoTeacher teacher(100, Rng(2));
  std::vector<int> cells;
  for (int k = 0; k < 100; ++k) {
    cells.clear();
    teacher.spikes(0.0, 1.0, &cells);
    ASSERT_EQ(cells.size(), 100u);
    EXPECT_EQ(cells.front(), 100);  // the antagonist group only
  }
}

}  // namespace
}  // namespace vorbench
