# solver/learning/: DTW, GMM/GMR, primitives, the synthetic tutor — its own library (depends on model only).
file(GLOB MOTIF_LEARNING_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/learning/*.cc)
add_library(motif_learning STATIC ${MOTIF_LEARNING_SOURCES})
target_link_libraries(motif_learning PUBLIC motif_model PRIVATE motif_warnings)

# solver/: IK, attractor, rollout, controller, optim/ (problem, costs, backends) and movement/
# (what a movement is: robot description, preparatory reach, tasks, via-points, pairs, checks).
file(GLOB_RECURSE MOTIF_SOLVER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
list(FILTER MOTIF_SOLVER_SOURCES EXCLUDE REGEX "/solver/learning/")
add_library(motif_solver STATIC ${MOTIF_SOLVER_SOURCES})
target_link_libraries(motif_solver PUBLIC motif_model motif_learning PkgConfig::IPOPT ${NLOPT_LIBRARIES}
                                       PRIVATE motif_warnings)
# Robot descriptions may reference robots in the shared folder ("${MOTIF_SHARED_DIR}/robots/…").
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/movement/robot_description.cc PROPERTIES
                            COMPILE_DEFINITIONS "MOTIF_SHARED_DIR=\"${MOTIF_SHARED_DIR}\"")
