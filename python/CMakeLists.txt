# The Python module `basalt`: the compiled core _basalt (pybind11) and the pure-Python package,
# both laid out in ${CMAKE_BINARY_DIR}/python/basalt, so that PYTHONPATH=build/python imports it.
pybind11_add_module(_basalt src/basalt_module.cpp)
target_link_libraries(_basalt PRIVATE basalt_coupling basalt_warnings)
set_target_properties(_basalt PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python/basalt)
set(BASALT_PY_SOURCES basalt/__init__.py)
foreach(f ${BASALT_PY_SOURCES})
  configure_file(${f} ${CMAKE_BINARY_DIR}/python/${f} COPYONLY)
endforeach()
install(TARGETS _basalt LIBRARY DESTINATION ${BASALT_PYTHON_INSTALL_DIR}/basalt)
install(FILES ${BASALT_PY_SOURCES} DESTINATION ${BASALT_PYTHON_INSTALL_DIR}/basalt)
install(DIRECTORY ${CMAKE_SOURCE_DIR}/coupling/scripts/ DESTINATION ${BASALT_PYTHON_INSTALL_DIR}/basalt/scripts)
