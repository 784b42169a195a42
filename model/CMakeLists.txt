file(GLOB MOTIF_MODEL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(motif_model STATIC ${MOTIF_MODEL_SOURCES})
target_include_directories(motif_model PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(motif_model PUBLIC Eigen3::Eigen urdfdom::urdfdom_model fcl nlohmann_json::nlohmann_json
                                      PRIVATE motif_warnings)
target_compile_definitions(motif_model PUBLIC MOTIF_ASSET_DIR="${CMAKE_CURRENT_SOURCE_DIR}/assets")
pkg_check_modules(TINYXML2 REQUIRED IMPORTED_TARGET tinyxml2)
target_link_libraries(motif_model PRIVATE PkgConfig::TINYXML2)
# COLLADA (.dae) collision meshes (model/collada.h): Debian's libassimp-dev 5.2.
find_package(assimp 5.2 REQUIRED CONFIG)
target_link_libraries(motif_model PRIVATE assimp::assimp)
