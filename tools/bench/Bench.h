#pragma once
/// @file Bench.h
/// @brief Tiny benchmark harness for tools/bench: each bench_*.cpp registers functions that add
/// named numbers to one JSON report. Speed targets are ratios of numbers measured in one run.

#include <nlohmann/json.hpp>

#include <chrono>
#include <functional>
#include <string>
#include <vector>

namespace handvdb::bench {

struct Options {
    std::string dataDir; ///< MyoHand folder, empty when absent
    bool quick = false;  ///< smaller sizes, for a smoke run
};

using BenchFn = std::function<void(const Options&, nlohmann::json& out)>;

struct Registration {
    Registration(const std::string& name, BenchFn fn);
};

std::vector<std::pair<std::string, BenchFn>>& registry();

/// Wall-clock seconds of the best of `repeats` calls of fn.
double bestSeconds(const std::function<void()>& fn, int repeats = 3);

} // namespace handvdb::bench
