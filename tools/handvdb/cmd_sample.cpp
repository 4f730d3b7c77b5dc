#include "Commands.h"

#include "core/Error.h"

namespace handvdb::cli {

void addSampleCommand(CLI::App& app) {
    auto* cmd = app.add_subcommand("sample", "(not implemented yet)");
    cmd->callback([] { throw Error("sample: not implemented yet"); });
}

} // namespace handvdb::cli
