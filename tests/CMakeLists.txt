# One Catch2 binary; every TEST_CASE becomes its own ctest test (catch_discover_tests). The
# sub-folders mirror the folders under test (core/, ot/, nn/, data/, envs/, agents/, runner/, cli/).
file(GLOB_RECURSE OTQL_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
# The libFuzzer targets (tests/fuzz/) are built by their own scripts with clang, not into this binary.
list(FILTER OTQL_TEST_SOURCES EXCLUDE REGEX "/fuzz/")
add_executable(otql_tests ${OTQL_TEST_SOURCES})
target_link_libraries(otql_tests PRIVATE otql_serve Catch2::Catch2)
target_precompile_headers(otql_tests REUSE_FROM otql_core)
otql_set_warnings(otql_tests)

include(Catch)
# 600 s: the [slow] expert cases ran past 300 s when the machine was shared three ways (2026-12-24).
catch_discover_tests(otql_tests PROPERTIES TIMEOUT 600)

# CLI contract tests: exit codes and messages of the real binary.
add_test(NAME cli_errors COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/cli_errors.sh $<TARGET_FILE:otql_cli>
         ${PROJECT_SOURCE_DIR})
set_tests_properties(cli_errors PROPERTIES TIMEOUT 300)
# `otql config show`: the listing, overrides, agent keys, errors (exit 2) and the --help pointers.
add_test(NAME config_show COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/config_show.sh $<TARGET_FILE:otql_cli>)
set_tests_properties(config_show PROPERTIES TIMEOUT 300)
# The paper-scale configs are generated up to date and all load (tests/cli/paper_configs.sh).
add_test(NAME paper_configs COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/paper_configs.sh $<TARGET_FILE:otql_cli>
         ${PROJECT_SOURCE_DIR})
set_tests_properties(paper_configs PROPERTIES TIMEOUT 300)
# Resumable collection in chunks (tests/cli/collect_chunks.sh).
add_test(NAME collect_chunks COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/collect_chunks.sh $<TARGET_FILE:otql_cli>)
set_tests_properties(collect_chunks PROPERTIES TIMEOUT 300)
# otql_cli_test(NAME SCRIPT TIMEOUT [ARGS...]): bash tests/SCRIPT <the otql binary> ARGS... as a ctest test.
function(otql_cli_test name script timeout)
  add_test(NAME ${name} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/${script} $<TARGET_FILE:otql_cli> ${ARGN})
  set_tests_properties(${name} PROPERTIES TIMEOUT ${timeout})
endfunction()
# SIGTERM/SIGINT checkpoints, appended logs, extending a finished run, checkpoint upkeep.
otql_cli_test(stop_signal cli/stop_signal.sh 300)
# The README's tour, at tiny sizes.
otql_cli_test(tour cli/tour.sh 600 ${PROJECT_SOURCE_DIR})
# TensorBoard event files read back by an independent reader.
otql_cli_test(tensorboard cli/tensorboard.sh 300)
# The walking expert's CLI: export --agent-only, oracle, antmaze collection.
otql_cli_test(walking_expert cli/walking_expert.sh 300 ${PROJECT_SOURCE_DIR})
# Torch-free tests skip the torch PCH (see the top-level CMakeLists).
set_source_files_properties(core/test_config.cpp envs/test_envs.cpp data/test_dataset.cpp envs/test_vec_env.cpp envs/test_render.cpp envs/manip/test_manip.cpp envs/manip/test_scene.cpp envs/manip/test_plan.cpp core/test_hostile_inputs.cpp core/test_fuzz.cpp core/test_process_setup.cpp main.cpp
                            PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
# The torch tests are compiled in unity batches: each torch TU costs ~15–20 s here even with
# the PCH, so 7 files in 2 batches save about a minute of a clean build.
set_target_properties(otql_tests PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 4)
set_source_files_properties(core/test_config.cpp envs/test_envs.cpp data/test_dataset.cpp envs/test_vec_env.cpp envs/test_render.cpp envs/manip/test_manip.cpp envs/manip/test_scene.cpp envs/manip/test_plan.cpp core/test_hostile_inputs.cpp core/test_fuzz.cpp core/test_process_setup.cpp main.cpp
                            PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
# Kill-and-resume equivalence with the real binary and SIGKILL.
add_test(NAME resume_sigkill COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/resume_sigkill.sh $<TARGET_FILE:otql_cli>)
set_tests_properties(resume_sigkill PROPERTIES TIMEOUT 300)
# The RL benchmarks run and write their documented JSON fields.
add_test(NAME bench_smoke COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/bench_smoke.sh $<TARGET_FILE:otql_cli>
         ${PROJECT_SOURCE_DIR})
# 600 s: the peer part starts Python with torch seven times (about 5 s each on a busy 2-core machine).
set_tests_properties(bench_smoke PROPERTIES TIMEOUT 600)
# Issue 16 end to end, tiny: pretrain -> SFT -> rounds -> OTQL -> tables, and the backbone's CLI errors.
add_test(NAME vla_protocol COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/vla_protocol.sh $<TARGET_FILE:otql_cli>
         ${PROJECT_SOURCE_DIR})
set_tests_properties(vla_protocol PROPERTIES TIMEOUT 600)
# The include rule of docs/design.md: no folder includes one above it or beside it.
add_test(NAME layers COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/layers.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(layers PROPERTIES TIMEOUT 60)
# scripts/aggregate: last-3-evaluation headline, mean ± std over seeds, unfinished runs counted.
add_test(NAME aggregate COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/aggregate.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(aggregate PROPERTIES TIMEOUT 60)
# scripts/archive_results: finished runs' small files kept in the repository (docs/results/).
add_test(NAME archive_results COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/archive_results.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(archive_results PROPERTIES TIMEOUT 60)
# scripts/family_table.py: the paper's Table 1 layout per task family from aggregate's CSV.
add_test(NAME family_table COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/family_table.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(family_table PROPERTIES TIMEOUT 60)
# scripts/to_ogbench_npz.py: tiny collected datasets converted; trajectory ends match the episodes.
add_test(NAME to_ogbench_npz COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/to_ogbench_npz.sh
         $<TARGET_FILE:otql_cli> ${PROJECT_SOURCE_DIR})
set_tests_properties(to_ogbench_npz PROPERTIES TIMEOUT 120)
# A full disk mid-run and from the start (tmpfs mounts; skipped where mounting is not allowed).
add_test(NAME disk_full COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/disk_full.sh $<TARGET_FILE:otql_cli>)
set_tests_properties(disk_full PROPERTIES TIMEOUT 120 SKIP_RETURN_CODE 77)
# scripts/sweep.sh's command line (--help, exit 2, --root, {task}, dataset.path from --set), dry runs
# plus one tiny real sweep with the binary.
add_test(NAME sweep_cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/sweep_cli.sh ${PROJECT_SOURCE_DIR}
         $<TARGET_FILE:otql_cli>)
set_tests_properties(sweep_cli PROPERTIES TIMEOUT 180)
# scripts/manip_experiments.sh (issue 12's driver): arguments, a missing dataset, the task2 stage,
# archived runs skipped; dry runs in a scratch copy of scripts/ and configs/.
add_test(NAME manip_experiments COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/manip_experiments.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(manip_experiments PROPERTIES TIMEOUT 120)
# scripts/bench_ab.sh (alternating A/B timing of builds) against stand-in binaries: arguments,
# dry run, alternation, medians, a failing build.
add_test(NAME bench_ab COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/bench_ab.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(bench_ab PROPERTIES TIMEOUT 60)
# scripts/plot.py on plain run folders and above a sweep (markers, seeds), plot_moons.py ticks and legend.
add_test(NAME plot COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/plot.sh ${PROJECT_SOURCE_DIR} $<TARGET_FILE:otql_cli>)
set_tests_properties(plot PROPERTIES TIMEOUT 180)
# scripts/sweep.sh --slurm against a private single-node Slurm (munged, slurmctld, slurmd on
# localhost, all in a temp dir): a 2 x 2 array sweep aggregated, one task scancel'ed and resumed
# on resubmission. Skipped (77) without the slurmctld/slurmd/slurm-client/munge packages;
# `ctest -LE slurm` leaves it out.
add_test(NAME slurm_local COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/slurm_local.sh $<TARGET_FILE:otql_cli>
         ${PROJECT_SOURCE_DIR})
set_tests_properties(slurm_local PROPERTIES TIMEOUT 240 SKIP_RETURN_CODE 77 LABELS slurm)
# What a new user meets: --json of collect/train, progress + ETA, resume of a finished run, eval
# --checkpoint by name, the missing-dataset hint, threads from the affinity mask, the OpenMP wait.
add_test(NAME usability COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/usability.sh $<TARGET_FILE:otql_cli>
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(usability PROPERTIES TIMEOUT 300)
# `otql export` loaded and run from Python (python/otql_policy_check.py) against the C++
# agents' actions; skipped where /usr/bin/python3 has no torch (python3-torch).
add_test(NAME export_python COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/export_python.sh $<TARGET_FILE:otql_cli>
         ${PROJECT_SOURCE_DIR})
set_tests_properties(export_python PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77)
# `otql serve` with the real binary: refusals, token, Python client vs the exported module,
# sim-client, bench serve, SIGKILL during SendEpisode, SIGTERM, a full disk (tests/serve/serve_cli.sh).
add_test(NAME serve_cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/serve/serve_cli.sh $<TARGET_FILE:otql_cli> ${PROJECT_SOURCE_DIR})
set_tests_properties(serve_cli PROPERTIES TIMEOUT 600)
# runner.mode: rounds, rounds.source: external through otql train + otql sim-client, with a
# trainer SIGKILLed mid-round and resumed (tests/serve/serve_rounds.sh).
add_test(NAME serve_rounds COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/serve/serve_rounds.sh $<TARGET_FILE:otql_cli>)
set_tests_properties(serve_rounds PROPERTIES TIMEOUT 600)
# The serve request decoder under libFuzzer with ASan + UBSan (clang-14), 30 s from a corpus of
# valid messages (tests/fuzz/serve_decode.sh).
add_test(NAME fuzz_serve_decode COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/serve_decode.sh ${PROJECT_SOURCE_DIR}
         ${PROJECT_BINARY_DIR} 30)
set_tests_properties(fuzz_serve_decode PROPERTIES TIMEOUT 300)
# Paths relative to their config file / the current directory; resume and eval from anywhere.
otql_cli_test(paths cli/paths.sh 300 ${PROJECT_SOURCE_DIR})
# scripts/quickstart.sh --no-build --quick --out DIR (the caller's directory), and its refusal.
add_test(NAME quickstart COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/quickstart.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(quickstart PROPERTIES TIMEOUT 300)
# The policy server under attack: status codes, broken policies, floods, hot swaps (tests/serve/serve_attacks.sh).
add_test(NAME serve_attacks COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/serve/serve_attacks.sh $<TARGET_FILE:otql_cli> ${PROJECT_SOURCE_DIR})
set_tests_properties(serve_attacks PROPERTIES TIMEOUT 600)
# The episode intake (decode -> store -> read back) under libFuzzer with ASan + UBSan, 30 s (tests/fuzz/episode_store.sh).
add_test(NAME fuzz_episode_store COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/episode_store.sh ${PROJECT_SOURCE_DIR}
         ${PROJECT_BINARY_DIR} 30)
set_tests_properties(fuzz_episode_store PROPERTIES TIMEOUT 300)
