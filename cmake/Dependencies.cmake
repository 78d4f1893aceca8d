# Debian bookworm packages (see scripts/install-deps.sh and ../shared/notes/toolchain.md).
find_package(SUNDIALS 6.4 REQUIRED CONFIG COMPONENTS cvode nvecserial sunmatrixband sunlinsolband)
find_package(GSL 2.7 REQUIRED)
find_package(Eigen3 3.4 REQUIRED CONFIG) # DEM vectors; the CFD module's sparse pressure solve
find_package(OpenMP REQUIRED COMPONENTS CXX) # DEM force loop threads
find_package(fmt 9 REQUIRED CONFIG)
find_package(tomlplusplus 3 REQUIRED CONFIG)
find_package(CLI11 2 REQUIRED CONFIG)
find_package(nlohmann_json 3.11 REQUIRED CONFIG)
if(PROPDUNE_BUILD_TESTS)
  find_package(Catch2 2 REQUIRED CONFIG)
endif()
if(PROPDUNE_BUILD_BENCH)
  find_package(benchmark REQUIRED CONFIG)
endif()
