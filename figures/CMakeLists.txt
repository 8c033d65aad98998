# Plots and figures from the runs' results (cairo, PNG).
wardfleet_module(figures
  SOURCES
    src/figures.cpp
    src/plot.cpp
  MODULES controller map runs
  LIBRARIES PkgConfig::CAIRO)
