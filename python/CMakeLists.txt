# The Python module (docs/python.md): `cascade`, a package around the pybind11 extension
# `cascade._cascade`, for Debian's system Python 3. Built into build/<preset>/python/cascade/
# (the tests import it from there); `cmake --install` puts it where that Python finds it.
# (Python and pybind11 are found by the top CMakeLists.txt.)

set(CASCADE_PYTHON_PACKAGE ${PROJECT_BINARY_DIR}/python/cascade)
pybind11_add_module(cascade_python MODULE NO_EXTRAS cascade_module.cpp)
target_link_libraries(cascade_python PRIVATE cascade)
target_compile_definitions(cascade_python PRIVATE CASCADE_VERSION="${PROJECT_VERSION}")
set_target_properties(cascade_python PROPERTIES OUTPUT_NAME _cascade LIBRARY_OUTPUT_DIRECTORY ${CASCADE_PYTHON_PACKAGE})
foreach(f __init__.py _toml.py __init__.pyi _cascade.pyi py.typed)
  configure_file(cascade/${f} ${CASCADE_PYTHON_PACKAGE}/${f} COPYONLY)
endforeach()

# Where Debian's python3 looks for locally installed packages (/usr/local/lib/python3.X/dist-packages).
set(CASCADE_PYTHON_INSTALL_DIR "lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/dist-packages"
    CACHE STRING "Where `cmake --install` puts the Python package (relative to the install prefix)")
install(TARGETS cascade_python LIBRARY DESTINATION ${CASCADE_PYTHON_INSTALL_DIR}/cascade COMPONENT python)
install(FILES cascade/__init__.py cascade/_toml.py cascade/__init__.pyi cascade/_cascade.pyi cascade/py.typed
        DESTINATION ${CASCADE_PYTHON_INSTALL_DIR}/cascade COMPONENT python)
