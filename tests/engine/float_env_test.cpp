#include "engine/float_env.h"

#include <gtest/gtest.h>

#include <cmath>

#include "engine/network.h"

namespace vorbench {
namespace {

#if defined(__SSE__) || defined(__x86_64__)
// 1e-300 * 1e-10 lies below the smallest normal double (2.2e-308): IEEE gives a subnormal.
double tiny_product() {
  volatile double a = 1e-300, b = 1e-10;
  return a * b;
}

// The control bits of MXCSR (rounding, masks, FTZ, DAZ), without the sticky exception flags.
unsigned control_bits() { return _mm_getcsr() & ~FlushSubnormals::kFlags; }

TEST(FlushSubnormals, ASubnormalIsZeroInsideAndTheCallersModeComesBack) {
  const unsigned before = control_bits();
  ASSERT_EQ(std::fpclassify(tiny_product()), FP_SUBNORMAL);
  {
    const FlushSubnormals flush;
    EXPECT_EQ(tiny_product(), 0.0);
    volatile double normal = 3.0;
    EXPECT_EQ(normal * 0.5, 1.5);  // normal numbers as before
  }
  EXPECT_EQ(control_bits(), before);
  EXPECT_EQ(std::fpclassify(tiny_product()), FP_SUBNORMAL);
}

TEST(FlushSubnormals, TheNetworkLeavesTheCallersModeAsItWas) {
  for (int threads : {1, 2}) {
    NetworkParams p;
    p.threads = threads;
    Network net(p, 3);
    const unsigned before = control_bits();
    net.set_inputs(100.0, 1.0, 0.0);
    net.advance_to(20.0);
    EXPECT_EQ(control_bits(), before) << threads << " threads";
    EXPECT_EQ(std::fpclassify(tiny_product()), FP_SUBNORMAL);
  }
}
#endif

}  // namespace
}  // namespace vorbench
