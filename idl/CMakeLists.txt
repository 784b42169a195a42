# DDS types: generated C code stays in the build tree.
file(GLOB MOTIF_IDL_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.idl)
idlc_generate(TARGET motif_idl FILES ${MOTIF_IDL_FILES} WARNINGS no-implicit-extensibility)
