# End-to-end tests of the basalt executable (exit codes, files, messages).
foreach(t version_names_the_built_tree check_accepts_default check_refuses_bad_case check_refuses_missing_file
          solve_local_writes_schema solve_all_models_with_plot solve_no_steady_flow
          solve_unknown_model closures_json fit_recovers_local_model_laws
          compare_reuse_against_itself sweep_hstop_brackets_the_law sweep_draws_its_figures
          sweep_refuses_bad_axis
          run_writes_snapshots run_resume_keeps_steady_state run_stops_at_target_error
          run_continuum_start_checks_impact_speed hstop_resumes_where_it_stopped
          calibrate_reproduces_the_shipped_closure calibrate_refuses_incomplete_run
          calibrate_kinetic_reproduces_the_shipped_phi_c calibrate_column_wall_reproduces_the_shipped_table
          calibrate_softness_refuses_runs_it_cannot_use calibrate_pouliquen_reproduces_the_shipped_files
          calibrate_development_reproduces_the_shipped_files
          sweep_nonlocal_matches_solve
          run_starts_from_the_nonlocal_model run_starts_from_a_stored_profile run_starts_from_another_base_s_particles
          run_refuses_a_second_run_into_its_directory
          run_refuses_a_checkpoint_of_another_case export_writes_the_lammps_deck
          shear_writes_the_rheology shear_refuses_bad_case wall_shear_writes_the_walls_state wall_shear_resumes_after_a_signal wall_shear_refuses_bad_case)
  add_test(NAME cli.${t} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:basalt>
           ${CMAKE_SOURCE_DIR} ${t})
  set_tests_properties(cli.${t} PROPERTIES SKIP_RETURN_CODE 77 LABELS cli)
endforeach()
add_test(NAME cli.export_runs_in_liggghts_and_imports
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/export_test.sh $<TARGET_FILE:basalt> ${CMAKE_SOURCE_DIR})
set_tests_properties(cli.export_runs_in_liggghts_and_imports PROPERTIES SKIP_RETURN_CODE 77 LABELS "cli;peers")
# Resume under kill -9 at many random moments, bitwise against an uninterrupted run (~15 s).
add_test(NAME cli.run_resumes_bitwise_after_kill9
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/kill_resume_test.sh $<TARGET_FILE:basalt> ${CMAKE_SOURCE_DIR})
set_tests_properties(cli.run_resumes_bitwise_after_kill9 PROPERTIES LABELS "cli;slow")
# `basalt shallow` (docs/shallow.md).
foreach(t shallow_writes_fields_front_and_summary shallow_spacetime_figure shallow_refuses_bad_case)
  add_test(NAME cli.${t} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/shallow_test.sh $<TARGET_FILE:basalt>
           ${CMAKE_SOURCE_DIR} ${t})
  set_tests_properties(cli.${t} PROPERTIES SKIP_RETURN_CODE 77 LABELS cli)
endforeach()
# `basalt branches` (docs/column-branches.md, "Branches and their stability").
foreach(t branches_writes_the_folds_and_the_reached_branch branches_refuses_bad_input)
  add_test(NAME cli.${t} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/branches_test.sh $<TARGET_FILE:basalt>
           ${CMAKE_SOURCE_DIR} ${t})
  set_tests_properties(cli.${t} PROPERTIES SKIP_RETURN_CODE 77 LABELS cli)
endforeach()
