// Small parsing helpers shared by the subcommands.
#include "Commands.h"

#include <sstream>

namespace handvdb::cli {

std::vector<std::string> splitList(const std::string& s) {
    std::vector<std::string> out;
    std::stringstream in(s);
    std::string item;
    while (std::getline(in, item, ',')) {
        const auto b = item.find_first_not_of(" \t"), e = item.find_last_not_of(" \t");
        if (b != std::string::npos) out.push_back(item.substr(b, e - b + 1));
    }
    return out;
}

void addSkinSmoothingOption(CLI::App& cmd, double& skinSmoothingMm) {
    cmd.add_option("--skin-smoothing", skinSmoothingMm,
                   "smooth the skin at this length in mm (about a Gaussian's sigma; 0: off): "
                   "flattens its ripples, keeps every organ inside it; needs a rig with a skin "
                   "(docs/skin.md, Smoothing)")
        ->capture_default_str();
}

} // namespace handvdb::cli
