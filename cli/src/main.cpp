#include "wardfleet/cli/commands.hpp"

int main(int argc, char** argv) { return wardfleet::cli::RunCommandLine(argc, argv); }
