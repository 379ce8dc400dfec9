# The default scene is scenes/pour.toml itself, embedded at configure time: one source of truth.
file(READ ${PROJECT_SOURCE_DIR}/scenes/pour.toml DEFAULT_SCENE)
configure_file(default_scene.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/default_scene.cpp @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/scenes/pour.toml)

add_executable(cascade_cli main.cpp neighbors_command.cpp bench_command.cpp run_command.cpp render_command.cpp
               render_frames.cpp
               ${CMAKE_CURRENT_BINARY_DIR}/default_scene.cpp)
target_include_directories(cascade_cli PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(cascade_cli PRIVATE CASCADE_VERSION="${PROJECT_VERSION}")
set_target_properties(cascade_cli PROPERTIES OUTPUT_NAME cascade
                      RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
target_link_libraries(cascade_cli PRIVATE cascade cascade_bench CLI11::CLI11)
