#include "Commands.h"

#include "core/Error.h"

namespace handvdb::cli {

void addInfoCommand(CLI::App& app) {
    auto* cmd = app.add_subcommand("info", "(not implemented yet)");
    cmd->callback([] { throw Error("info: not implemented yet"); });
}

} // namespace handvdb::cli
