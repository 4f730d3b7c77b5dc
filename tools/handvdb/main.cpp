// handvdb: command-line front end. Thin: parsing and printing only; the work is in the library.
#include "Commands.h"

#include "core/Error.h"

#include <openvdb/openvdb.h>

#include <iostream>

int main(int argc, char** argv) {
    CLI::App app{"handvdb: a human hand built from the inside out (bones, tendons, muscles, skin) "
                 "as sparse OpenVDB level sets"};
    app.require_subcommand(1);
    app.set_version_flag("--version", std::string(HANDVDB_VERSION));
    handvdb::cli::addPrepareCommand(app);
    handvdb::cli::addSampleCommand(app);
    handvdb::cli::addInfoCommand(app);
    handvdb::cli::addSkeletonCommand(app);
    handvdb::cli::addMeshCommand(app);
    handvdb::cli::addRenderCommand(app);
    handvdb::cli::addValidateCommand(app);
    handvdb::cli::addCompareCommand(app);
    handvdb::cli::addConvergeCommand(app);

    handvdb::cli::addAnimateCommand(app);
    handvdb::cli::addDemoCommand(app);

    if (argc > 1 && argv[1][0] != '-') {
        bool known = false;
        std::string names;
        for (const CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) {
            known = known || sub->get_name() == argv[1];
            names += (names.empty() ? "" : ", ") + sub->get_name();
        }
        if (!known) {
            std::cerr << "handvdb: unknown subcommand '"
                      << handvdb::escapeControlCharacters(argv[1]) << "' (subcommands: " << names
                      << ")\n";
            return 2;
        }
    }

    openvdb::initialize();
    try {
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForAllHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForVersion& e) {
        return app.exit(e);
    } catch (const CLI::ParseError& e) {
        std::cerr << "handvdb: " << handvdb::escapeControlCharacters(e.what())
                  << " (see handvdb --help)\n";
        return e.get_exit_code() ? e.get_exit_code() : 2;
    } catch (const handvdb::Error& e) {
        std::cerr << "handvdb: error: " << e.what() << "\n";
        return 1;
    } catch (const std::exception& e) {
        std::cerr << "handvdb: error: " << handvdb::escapeControlCharacters(e.what()) << "\n";
        return 1;
    }
    return 0;
}
