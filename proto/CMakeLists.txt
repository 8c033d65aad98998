# The IDL, compiled by Cyclone DDS's idlc into C types and topic descriptors (idlc_generate makes
# an interface library whose generated sources compile into this one).
idlc_generate(TARGET wardfleet_idl FILES idl/wardfleet.idl WARNINGS no-implicit-extensibility)

# json_output: the JSON text of every output at the edge (the --json outputs, summary files, logs).
wardfleet_module(proto
  SOURCES src/dds.cpp src/topics.cpp src/json_output.cpp
  LIBRARIES wardfleet_idl CycloneDDS::ddsc nlohmann_json::nlohmann_json)
