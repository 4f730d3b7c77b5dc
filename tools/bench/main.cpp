// handvdb-bench: runs the registered benchmarks and prints one JSON object.
#include "Bench.h"

#include <CLI/CLI.hpp>
#include <openvdb/openvdb.h>

#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <regex>

namespace handvdb::bench {

std::vector<std::pair<std::string, BenchFn>>& registry() {
    static std::vector<std::pair<std::string, BenchFn>> r;
    return r;
}

Registration::Registration(const std::string& name, BenchFn fn) {
    registry().emplace_back(name, std::move(fn));
}

double bestSeconds(const std::function<void()>& fn, int repeats) {
    double best = 1e300;
    for (int i = 0; i < repeats; ++i) {
        const auto t0 = std::chrono::steady_clock::now();
        fn();
        const auto t1 = std::chrono::steady_clock::now();
        best = std::min(best, std::chrono::duration<double>(t1 - t0).count());
    }
    return best;
}

} // namespace handvdb::bench

int main(int argc, char** argv) {
    using namespace handvdb::bench;
    CLI::App app{"handvdb-bench: benchmarks, JSON on stdout"};
    Options opt;
    std::string filter = ".*";
    const char* env = std::getenv("HANDVDB_DATA");
    opt.dataDir = env ? env : "../shared/data/myohand";
    app.add_option("--data", opt.dataDir, "MyoHand folder");
    app.add_option("--filter", filter, "regular expression on benchmark names");
    app.add_flag("--quick", opt.quick, "smaller problem sizes");
    CLI11_PARSE(app, argc, argv);
    if (!std::filesystem::exists(opt.dataDir + "/bones.obj")) opt.dataDir.clear();
    openvdb::initialize();
    nlohmann::json report;
    report["data_dir"] = opt.dataDir;
    const std::regex re(filter);
    for (auto& [name, fn] : registry()) {
        if (!std::regex_search(name, re)) continue;
        std::cerr << "bench: " << name << "\n";
        nlohmann::json out;
        fn(opt, out);
        report[name] = out;
    }
    std::cout << report.dump(2) << std::endl;
    return 0;
}
