# Library part of service/ (DDS, state chart, command implementations) ...
file(GLOB MOTIF_SERVICE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc ${CMAKE_CURRENT_SOURCE_DIR}/plot/*.cc
                               ${CMAKE_CURRENT_SOURCE_DIR}/dds/*.cc ${CMAKE_CURRENT_SOURCE_DIR}/batch/*.cc)
add_library(motif_service STATIC ${MOTIF_SERVICE_SOURCES})
target_link_libraries(motif_service PUBLIC motif_solver motif_sim motif_idl CycloneDDS::ddsc CLI11::CLI11
                                        Threads::Threads PRIVATE motif_warnings)
# ... and the one executable. Each subcommand is a file in cli/ that registers itself.
file(GLOB MOTIF_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cc)
add_executable(motif ${MOTIF_CLI_SOURCES})
target_link_libraries(motif PRIVATE motif_service motif_warnings)
set_target_properties(motif PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
target_compile_definitions(motif_service PRIVATE MOTIF_SERVICE_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
                                                 MOTIF_SOURCE_ROOT="${PROJECT_SOURCE_DIR}")
# The viewer (motif view) is its own library under viewer/.
add_subdirectory(viewer)
target_link_libraries(motif PRIVATE motif_viewer)
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/batch/ompl_log.cc PROPERTIES COMPILE_DEFINITIONS MOTIF_VERSION="${PROJECT_VERSION}")
