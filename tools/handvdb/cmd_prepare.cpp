#include "Commands.h"

#include "core/Error.h"

namespace handvdb::cli {

void addPrepareCommand(CLI::App& app) {
    auto* cmd = app.add_subcommand("prepare", "(not implemented yet)");
    cmd->callback([] { throw Error("prepare: not implemented yet"); });
}

} // namespace handvdb::cli
