file(GLOB_RECURSE MOTIF_SOLVER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(motif_solver STATIC ${MOTIF_SOLVER_SOURCES})
target_link_libraries(motif_solver PUBLIC motif_model PkgConfig::IPOPT ${NLOPT_LIBRARIES}
                                       PRIVATE motif_warnings)
