add_executable(cascade_cli main.cpp neighbors_command.cpp bench_command.cpp)
set_target_properties(cascade_cli PROPERTIES OUTPUT_NAME cascade
                      RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
target_link_libraries(cascade_cli PRIVATE cascade cascade_bench CLI11::CLI11)
