# Input and file formats: case files and their mapping onto the engines, the depth-averaged
# scene file, LAMMPS/LIGGGHTS dumps, profiles, output files, fits as JSON, the peer decks.
# May use analysis/ (docs/contributing.md, the dependency rule). Included by coupling/CMakeLists.txt.
target_sources(basalt_coupling PRIVATE
  ${CMAKE_CURRENT_LIST_DIR}/src/io/case.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/io/case_continuum.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/io/case_dem.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/io/case_describe.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/io/scene_mapping.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/io/shallow_case.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/io/output.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/io/lammps_dump.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/io/dump_import.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/io/profile_reader.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/io/fits_json.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/io/export_deck.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/io/deck_scripts.cpp
)
