// Seeds derived from seeds: the suite's states from the suite seed, a crumple's extra drops
// from the crumple's seed.
#pragma once

#include <cstdint>

namespace clothloop::app {

/// SplitMix64 (Steele, Lea and Flood 2014): a well-mixed, fully specified hash of a 64-bit
/// value, so seeds derived from neighbouring inputs are unrelated.
inline std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

}  // namespace clothloop::app
