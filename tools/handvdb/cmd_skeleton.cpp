#include "Commands.h"

#include "core/Error.h"

namespace handvdb::cli {

void addSkeletonCommand(CLI::App& app) {
    auto* cmd = app.add_subcommand("skeleton", "(not implemented yet)");
    cmd->callback([] { throw Error("skeleton: not implemented yet"); });
}

} // namespace handvdb::cli
