cmake_minimum_required(VERSION 3.18)
project(triaxcal VERSION 0.1.0 LANGUAGES CXX)

# Build configuration ---------------------------------------------------------
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(TRIAXCAL_BUILD_TESTS "Build the Catch2 test suite" ON)
# Off, the binary runs on any x86-64 CPU and still takes the kernel's AVX2+FMA loops where the CPU
# has them (chosen at run time: kernel/core/simd_path.h); on, the rest of the code is compiled for
# this CPU too, and the binary may not run on another. Both give the same bits.
option(TRIAXCAL_NATIVE "Tune for this machine's CPU (-march=native); off for portable binaries" OFF)
option(TRIAXCAL_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)

add_compile_options(-Wall -Wextra)
# sqrt() need not set errno: without this the compiler must treat it as a call with side effects
# and cannot vectorize the contact-force loop. Floating-point operations do not trap (we never
# enable FP exceptions): without this GCC may not execute a division or square root that sits
# under a condition in every lane, which only AVX-512 can mask, so with AVX2 or SSE2 the
# contact-force loop stayed scalar (2.7x slower on a Zen 3 machine). Neither changes any result.
add_compile_options(-fno-math-errno -fno-trapping-math)
# No contraction of a * b + c into a fused multiply-add unless the source asks (std::fma, FMA
# intrinsics). GCC decides contraction by tuning and vector width (Zen tunings avoid FMA chains
# in 256-bit loops but not in 512-bit ones), so an AVX2 and an AVX-512 build of the same source
# gave different packings and curves; now the same source gives the same bits on both.
add_compile_options(-ffp-contract=off)
# GCC 12's basic-block (SLP) vectorizer fuses a*b - c*d / a*b + c*d lane pairs into vfmaddsub
# on FMA targets even with -ffp-contract=off. It did so in Eigen's tridiagonal eigensolver (the
# network stability limit's last step), which is why a native and a portable build disagreed in
# that limit's last bit. Loop vectorization (the force pass's `omp simd`) is not affected.
# tests/scripts/check_fp_contraction.py fails if such an instruction appears again.
add_compile_options(-fno-tree-slp-vectorize)
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")
if(TRIAXCAL_NATIVE)
  add_compile_options(-march=native)
endif()
if(TRIAXCAL_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  # GCC 12 reports false "may be used uninitialized" inside libstdc++'s <regex> when the
  # sanitizers instrument it; the normal build stays warning-free with the full -Wall -Wextra.
  add_compile_options(-Wno-maybe-uninitialized)
  add_link_options(-fsanitize=address,undefined)
endif()

# Dependencies: Debian packages only (scripts/setup.sh installs them) -----------
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(NLopt REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 CONFIG REQUIRED)  # the command line (libcli11-dev, header-only)
# MPI (Debian's libopenmpi-dev) spreads a calibration's, a sweep's and a batch's runs over the
# ranks of `mpirun -np N triaxcal ...` (calibrate/distributed/). Optional: without it, or started
# without mpirun, the same binary runs as one process.
option(TRIAXCAL_MPI "Build with MPI when it is found" ON)
if(TRIAXCAL_MPI)
  set(MPI_CXX_SKIP_MPICXX ON)  # MPI's C interface from C++, not the deprecated C++ bindings
  find_package(MPI COMPONENTS CXX)
endif()

# The DEM kernel: knows nothing of calibration, JSON or NLopt --------------------
file(GLOB_RECURSE TRIAXCAL_KERNEL_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/kernel/*.cpp)
add_library(triaxcal_kernel STATIC ${TRIAXCAL_KERNEL_SOURCES})
target_include_directories(triaxcal_kernel PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(triaxcal_kernel PUBLIC Eigen3::Eigen OpenMP::OpenMP_CXX)
# Eigen's vectorized reductions add in an order set by the SIMD width, so dot products and norms
# differed in the last bits between an AVX2 and an AVX-512 machine: the network stability limit
# (and with it the time step under engine.time_step_limit_fraction) and Levenberg-Marquardt's
# steps, and a calibration then took another path. Scalar Eigen sums in index order everywhere.
# Its work here is small (Lanczos vectors, 4 x 4 systems); every target that sees Eigen gets it.
# It also keeps out GCC 12's false -Wmaybe-uninitialized from its AVX-512 headers, which
# Eigen's packet code set off on AVX-512 machines (GCC bug 105593).
target_compile_definitions(triaxcal_kernel PUBLIC EIGEN_DONT_VECTORIZE)

# Calibration, sweeps, configuration and the command line: drives the kernel ----
file(GLOB_RECURSE TRIAXCAL_CALIBRATE_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/calibrate/*.cpp)
list(FILTER TRIAXCAL_CALIBRATE_SOURCES EXCLUDE REGEX ".*/calibrate/main\\.cpp$")
add_library(triaxcal_calibrate STATIC ${TRIAXCAL_CALIBRATE_SOURCES})
target_link_libraries(triaxcal_calibrate PUBLIC triaxcal_kernel nlohmann_json::nlohmann_json
                                         CLI11::CLI11 PRIVATE NLopt::nlopt)
# The build's version, compiler, type and tuning, which `triaxcal --version` prints and the
# outputs record (calibrate/output/build_info.h). A generated header read by build_info.cpp alone, so a
# new version recompiles one file rather than the library.
configure_file(${PROJECT_SOURCE_DIR}/calibrate/output/build_config.h.in
               ${PROJECT_BINARY_DIR}/generated/calibrate/output/build_config.h @ONLY)
target_include_directories(triaxcal_calibrate PRIVATE ${PROJECT_BINARY_DIR}/generated)
if(TRIAXCAL_MPI AND MPI_CXX_FOUND)
  target_link_libraries(triaxcal_calibrate PUBLIC MPI::MPI_CXX)
  target_compile_definitions(triaxcal_calibrate PRIVATE TRIAXCAL_HAVE_MPI)
  message(STATUS "triaxcal: MPI ${MPI_CXX_VERSION} (mpirun -np N triaxcal ...)")
else()
  message(STATUS "triaxcal: without MPI (one process per job)")
endif()

add_executable(triaxcal calibrate/main.cpp)
target_link_libraries(triaxcal PRIVATE triaxcal_calibrate)

# Installation: `cmake --install build --prefix DIR` -----------------------------------
# The command, the plotting and report scripts, the example jobs (job files only, not the
# results committed beside them) and the data the jobs name by relative paths
# (../../data/lab/..., so data/ sits beside experiments/ as in the source tree), and the README.
include(GNUInstallDirs)
install(TARGETS triaxcal RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
set(TRIAXCAL_SHARE_DIR ${CMAKE_INSTALL_DATADIR}/triaxcal)
install(FILES scripts/report.py scripts/reproduce_paper.py
        DESTINATION ${TRIAXCAL_SHARE_DIR}/scripts)
install(DIRECTORY scripts/plot/ DESTINATION ${TRIAXCAL_SHARE_DIR}/scripts/plot
        FILES_MATCHING PATTERN "*.py" PATTERN "__pycache__" EXCLUDE)
install(DIRECTORY experiments/ DESTINATION ${TRIAXCAL_SHARE_DIR}/experiments
        FILES_MATCHING PATTERN "*.json" PATTERN "results" EXCLUDE)
install(DIRECTORY data/ DESTINATION ${TRIAXCAL_SHARE_DIR}/data)
install(FILES README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})

# Tests ---------------------------------------------------------------------------
if(TRIAXCAL_BUILD_TESTS)
  find_package(Catch2 2 REQUIRED)
  include(CTest)
  include(Catch)
  file(GLOB_RECURSE TRIAXCAL_TEST_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tests/*.cpp)
  add_executable(triaxcal_tests ${TRIAXCAL_TEST_SOURCES})
  target_link_libraries(triaxcal_tests PRIVATE triaxcal_calibrate Catch2::Catch2)
  target_compile_definitions(triaxcal_tests PRIVATE
    TRIAXCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}" TRIAXCAL_BINARY="$<TARGET_FILE:triaxcal>"
    TRIAXCAL_TEST_VERSION="${PROJECT_VERSION}")
  add_dependencies(triaxcal_tests triaxcal)
  # ctest -j runs several multi-threaded tests at once on few cores. libgomp's default waiting
  # (spinning) then lets a thread spin on a core that the thread it waits for needs: two 2-thread
  # kernel tests side by side on 2 cores took 259 s each in CI instead of 13-30 s (measured:
  # three such pairs 106 s spinning, 7.5 s with PASSIVE). Results do not depend on it.
  # A test that cannot test anything here (the AVX comparisons on a CPU without AVX2 and FMA)
  # prints TRIAXCAL_TEST_SKIPPED (tests/kernel/test_helpers.h) and ctest reports it skipped.
  catch_discover_tests(triaxcal_tests PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE"
                       SKIP_REGULAR_EXPRESSION "TRIAXCAL_TEST_SKIPPED:")
  # The plotting scripts, headless, on small synthetic fixture outputs (Debian's python3 has
  # matplotlib; a python3 elsewhere on PATH may not). The timeout only guards against hangs:
  # ~30-50 s alone, over 120 s on 2 cores shared with a running calibration.
  add_test(NAME plot_scripts COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/scripts/test_plots.py)
  set_tests_properties(plot_scripts PROPERTIES TIMEOUT 600 LABELS scripts)
  # The paper's reproduction report on a tiny batch simulated for the test (~25 s on one core).
  add_test(NAME reproduce_paper_script
           COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/scripts/test_reproduce_paper.py
                   $<TARGET_FILE:triaxcal>)
  set_tests_properties(reproduce_paper_script PROPERTIES TIMEOUT 600 LABELS scripts)
  # What the spheres cannot do, on hand-made fit and prediction folders with known answers (~2 s).
  add_test(NAME model_limits_script
           COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/scripts/test_model_limits.py)
  set_tests_properties(model_limits_script PROPERTIES TIMEOUT 120 LABELS scripts)
  # `mpirun -np 2` and `-np 3` against one process on tiny jobs (calibration, sweep, batch), a
  # rank killed mid-calibration and the resume (~2-3 min on 2 cores); skipped without MPI.
  add_test(NAME mpi_same_answers
           COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/scripts/test_mpi.py
                   $<TARGET_FILE:triaxcal>)
  set_tests_properties(mpi_same_answers PROPERTIES TIMEOUT 900 LABELS scripts
                       SKIP_REGULAR_EXPRESSION "TRIAXCAL_TEST_SKIPPED:")
  # The schedule count of scripts/mpi_schedule.py on hand-made journals (~1 s).
  add_test(NAME mpi_schedule_script
           COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/scripts/test_mpi_schedule.py)
  set_tests_properties(mpi_schedule_script PROPERTIES TIMEOUT 60 LABELS scripts)
  # A thousand generated bad job, sweep, calibration (with lab files) and batch files, each
  # checked for exit 2, a message naming the key and nothing written (~10 s on 2 cores).
  add_test(NAME fuzz_bad_inputs
           COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/scripts/fuzz_bad_inputs.py
                   $<TARGET_FILE:triaxcal>)
  set_tests_properties(fuzz_bad_inputs PROPERTIES TIMEOUT 300 LABELS scripts)
  # The contact-force loop must be vectorized in both its variants (bonded, unbonded): a scalar
  # variant gives the same numbers 2.5 times slower, which no other test can see. Checked on the
  # machine code of optimised builds only (the sanitizers' instrumentation changes the code).
  if(CMAKE_BUILD_TYPE STREQUAL "Release" AND NOT TRIAXCAL_SANITIZE)
    add_test(NAME pair_pass_vectorized
             COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/scripts/check_vectorized.py
                     $<TARGET_FILE:triaxcal_kernel>)
    set_tests_properties(pair_pass_vectorized PROPERTIES TIMEOUT 60 LABELS scripts)
    add_test(NAME no_unrequested_fma
             COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/scripts/check_fp_contraction.py
                     $<TARGET_FILE:triaxcal_kernel> $<TARGET_FILE:triaxcal_calibrate>)
    set_tests_properties(no_unrequested_fma PROPERTIES TIMEOUT 60 LABELS scripts)
  endif()
endif()
