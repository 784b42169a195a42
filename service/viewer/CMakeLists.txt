# The viewer behind `motif view`: page data from results, and the page (three.js inlined).
# page.html and viewer.js are embedded at build time; three.js comes from Debian's libjs-three
# at run time (/usr/share/javascript/three), so one binary writes pages without network.
set(MOTIF_VIEWER_ASSETS
  kPageHtml=${CMAKE_CURRENT_SOURCE_DIR}/page.html
  kViewerJs=${CMAKE_CURRENT_SOURCE_DIR}/viewer.js)
set(MOTIF_VIEWER_ASSET_CC ${CMAKE_CURRENT_BINARY_DIR}/viewer_assets.cc)
string(REPLACE ";" "|" MOTIF_VIEWER_ASSET_LIST "${MOTIF_VIEWER_ASSETS}")
add_custom_command(OUTPUT ${MOTIF_VIEWER_ASSET_CC}
  COMMAND ${CMAKE_COMMAND} "-DASSETS=${MOTIF_VIEWER_ASSET_LIST}" -DOUT=${MOTIF_VIEWER_ASSET_CC}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed.cmake
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/embed.cmake ${CMAKE_CURRENT_SOURCE_DIR}/page.html ${CMAKE_CURRENT_SOURCE_DIR}/viewer.js
  COMMENT "Embedding the viewer page" VERBATIM)

find_path(MOTIF_THREE_DIR three.min.js PATHS /usr/share/javascript/three NO_DEFAULT_PATH)
if(NOT MOTIF_THREE_DIR)
  message(STATUS "motif: libjs-three not found; motif view will ask for it at run time (bash .ci/setup installs it)")
  set(MOTIF_THREE_DIR /usr/share/javascript/three)
endif()

add_library(motif_viewer STATIC stl.cc view_parts.cc view_data.cc record_view.cc page.cc ${MOTIF_VIEWER_ASSET_CC})
target_link_libraries(motif_viewer PUBLIC motif_service PRIVATE motif_warnings)
target_compile_definitions(motif_viewer PRIVATE MOTIF_THREE_DIR="${MOTIF_THREE_DIR}"
                                                MOTIF_REQUEST_DIR="${PROJECT_SOURCE_DIR}/service/requests")
