# Plots and figures (cairo, PNG): the plotting library, a scenario run's panels, the floor plan
# picture of `map render` and of a fleet run.
wardfleet_module(figures
  SOURCES
    src/figures.cpp
    src/plot.cpp
    src/ward_picture.cpp
  MODULES controller map runs
  LIBRARIES PkgConfig::CAIRO)
