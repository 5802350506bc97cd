# The Python module `simip` (pybind11 from Debian's python3-pybind11): build/python/simip*.so.
pybind11_add_module(simip_python simip_module.cc)
set_target_properties(simip_python PROPERTIES OUTPUT_NAME simip
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(simip_python PRIVATE simip::loop)
target_compile_definitions(simip_python PRIVATE SIMIP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  SIMIP_VERSION="${PROJECT_VERSION}")
simip_target_defaults(simip_python)
# The Gymnasium adapter (pure Python, used when gymnasium is importable) beside the module.
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/simip_gym.py ${CMAKE_CURRENT_BINARY_DIR}/simip_gym.py
  COPYONLY)
