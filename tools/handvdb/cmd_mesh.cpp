#include "Commands.h"

#include "core/Error.h"

namespace handvdb::cli {

void addMeshCommand(CLI::App& app) {
    auto* cmd = app.add_subcommand("mesh", "(not implemented yet)");
    cmd->callback([] { throw Error("mesh: not implemented yet"); });
}

} // namespace handvdb::cli
