#pragma once
// Which compiled copy of a hot loop runs (docs/model.md §4.6, §5.4). The engines' sweeps over
// balls and pairs come in a baseline copy (SSE2 on x86-64) and, on x86-64 with GCC, an AVX2 copy
// chosen at run time, without -march. AVX2 without FMA performs each operation of the baseline
// with the same rounding, so both copies give the same bits; each engine's unit tests hold its
// copies to that.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define MILLSIM_HAS_AVX2_COPY 1
#else
#define MILLSIM_HAS_AVX2_COPY 0
#endif

namespace millsim {

/// Which copy of a loop runs: `automatic` takes AVX2 where the CPU has it (decided once).
enum class LoopCopy { automatic, baseline, avx2 };

/// True if this build has the AVX2 copies and this CPU runs them.
bool avx2_copy_available();

/// Whether `copy` means the AVX2 copy here; throws std::invalid_argument (naming `who`, the
/// loops' owner) for LoopCopy::avx2 where avx2_copy_available() is false.
bool use_avx2(LoopCopy copy, const char* who);

}  // namespace millsim
