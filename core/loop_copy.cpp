#include "core/loop_copy.hpp"

#include <stdexcept>
#include <string>

namespace millsim {

bool avx2_copy_available() {
#if MILLSIM_HAS_AVX2_COPY
  static const bool available = __builtin_cpu_supports("avx2");
  return available;
#else
  return false;
#endif
}

bool use_avx2(LoopCopy copy, const char* who) {
  if (copy == LoopCopy::avx2 && !avx2_copy_available())
    throw std::invalid_argument(std::string(who) + ": the AVX2 copy is not in this build or not supported by this CPU");
  return copy == LoopCopy::avx2 || (copy == LoopCopy::automatic && avx2_copy_available());
}

}  // namespace millsim
