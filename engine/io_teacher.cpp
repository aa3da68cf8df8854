#include "engine/io_teacher.h"

namespace vorbench {

IoTeacher::IoTeacher(int n, Rng r) : cells_per_group(n), rng(r) {}

void IoTeacher::spikes(double eps_ag, double eps_ant, std::vector<int>* cells) {
  Rng local = rng;  // in registers over the loop, as in MfEncoder::spikes
  for (int i = 0; i < 2 * cells_per_group; ++i) {
    const double eps = i < cells_per_group ? eps_ag : eps_ant;
    if (eps > local.uniform()) cells->push_back(i);
  }
  rng = local;
}

}  // namespace vorbench
