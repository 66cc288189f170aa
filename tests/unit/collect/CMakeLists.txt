# aecal::collect tests. The engine tests drive the simulator (aecal::sim) when it is built.
set(collect_test_sources test_search.cpp test_journal_safety.cpp test_journal_fuzz_corpus.cpp
  test_journal_compat.cpp)
# aecal::io: test_journal_compat.cpp calls the journal layout's codecs directly.
set(collect_test_libs aecal::collect aecal::io)
if(TARGET aecal::sim)
  list(APPEND collect_test_sources test_engine_sim.cpp test_session.cpp test_target_source.cpp
    test_sensitivity.cpp test_sweep_pose_at.cpp test_tour.cpp
    test_tracker_collect.cpp)
  list(APPEND collect_test_libs aecal::sim)
endif()
aecal_test(NAME collect_tests SOURCES ${collect_test_sources} LIBS ${collect_test_libs})
# test_journal_fuzz_corpus.cpp replays the journal parser's fuzz seeds.
target_include_directories(collect_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(collect_tests PRIVATE
  AECAL_JOURNAL_FUZZ_CORPUS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus"
  AECAL_JOURNAL_FIXTURE_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
# The journal's write + fsync promise under injected faults: its own executable because it
# replaces write() and fsync() for the whole program (test_journal_durability.cpp).
aecal_test(NAME collect_journal_durability_tests SOURCES test_journal_durability.cpp
  LIBS aecal::collect)
# Manual mode (collect/manual.hpp) on the simulator's devices.
if(TARGET aecal::sim)
  aecal_test(NAME collect_manual_tests SOURCES test_manual.cpp LIBS aecal::collect aecal::sim)
endif()
# aecal check (collect/check.hpp): the test, the plan and the update on the simulator.
if(TARGET aecal::sim AND TARGET aecal::solve)
  aecal_test(NAME collect_check_tests SOURCES test_check.cpp
    LIBS aecal::collect aecal::sim aecal::solve)
endif()
# The adaptive next-best-pose protocol (collect/adaptive.hpp): re-solves with the Ceres
# refinement, runs on the simulator.
if(TARGET aecal::sim AND TARGET aecal::solve)
  aecal_test(NAME collect_adaptive_tests SOURCES test_adaptive.cpp
    LIBS aecal::collect aecal::sim aecal::solve)
endif()
# Coverage of the predicted sigma on full simulated collections (collect + sim + solve).
if(TARGET aecal::sim AND TARGET aecal::solve)
  aecal_test(NAME collect_coverage_tests SOURCES test_coverage_collect.cpp
    LIBS aecal::collect aecal::sim aecal::solve)
endif()
# The journal parser's libFuzzer target (clang, -DAECAL_BUILD_FUZZERS=ON).
if(AECAL_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()
