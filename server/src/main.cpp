#include "wardfleet/server/commands.hpp"

int main(int argc, char** argv) { return wardfleet::server::RunCommandLine(argc, argv); }
