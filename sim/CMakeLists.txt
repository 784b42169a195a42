file(GLOB MOTIF_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(motif_sim STATIC ${MOTIF_SIM_SOURCES})
target_link_libraries(motif_sim PUBLIC motif_model PkgConfig::BULLET64 PRIVATE motif_warnings)
