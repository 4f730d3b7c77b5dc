#pragma once
/// @file Clock.h
/// @brief Wall-clock timing for progress lines, reports and benchmarks.

#include <chrono>

namespace handvdb {

/// @brief Seconds of wall-clock time (steady clock) since @a t0.
inline double secondsSince(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

} // namespace handvdb
