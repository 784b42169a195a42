# DDS types: generated C code stays in the build tree. idlc_generate gives an INTERFACE
# target whose sources would be compiled again into every consumer; compile them once here.
file(GLOB MOTIF_IDL_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.idl)
idlc_generate(TARGET motif_idl_generated FILES ${MOTIF_IDL_FILES} WARNINGS no-implicit-extensibility)
add_library(motif_idl STATIC)
target_link_libraries(motif_idl PRIVATE motif_idl_generated PUBLIC CycloneDDS::ddsc)
target_include_directories(motif_idl PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
