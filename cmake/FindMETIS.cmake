# FindMETIS: locate METIS 5 (Debian's libmetis-dev ships no CMake config).
#
# Defines the imported target METIS::METIS and the variables METIS_FOUND,
# METIS_INCLUDE_DIR, METIS_LIBRARY. Debian's build uses 32-bit idx_t and float real_t;
# the sizes are recorded in METIS_IDXTYPEWIDTH and METIS_REALTYPEWIDTH.
find_path(METIS_INCLUDE_DIR metis.h PATH_SUFFIXES metis)
find_library(METIS_LIBRARY NAMES metis)

if(METIS_INCLUDE_DIR AND EXISTS "${METIS_INCLUDE_DIR}/metis.h")
  file(STRINGS "${METIS_INCLUDE_DIR}/metis.h" _idx REGEX "^#define[ \t]+IDXTYPEWIDTH[ \t]+[0-9]+")
  string(REGEX REPLACE ".*IDXTYPEWIDTH[ \t]+([0-9]+).*" "\\1" METIS_IDXTYPEWIDTH "${_idx}")
  file(STRINGS "${METIS_INCLUDE_DIR}/metis.h" _real REGEX "^#define[ \t]+REALTYPEWIDTH[ \t]+[0-9]+")
  string(REGEX REPLACE ".*REALTYPEWIDTH[ \t]+([0-9]+).*" "\\1" METIS_REALTYPEWIDTH "${_real}")
  file(STRINGS "${METIS_INCLUDE_DIR}/metis.h" _maj REGEX "^#define[ \t]+METIS_VER_MAJOR[ \t]+[0-9]+")
  string(REGEX REPLACE ".*METIS_VER_MAJOR[ \t]+([0-9]+).*" "\\1" METIS_VERSION_MAJOR "${_maj}")
  set(METIS_VERSION "${METIS_VERSION_MAJOR}")
endif()

include(FindPackageHandleStandardArgs)
find_package_handle_standard_args(METIS REQUIRED_VARS METIS_LIBRARY METIS_INCLUDE_DIR VERSION_VAR METIS_VERSION)

if(METIS_FOUND AND NOT TARGET METIS::METIS)
  add_library(METIS::METIS UNKNOWN IMPORTED)
  set_target_properties(METIS::METIS PROPERTIES
    IMPORTED_LOCATION "${METIS_LIBRARY}"
    INTERFACE_INCLUDE_DIRECTORIES "${METIS_INCLUDE_DIR}"
    INTERFACE_COMPILE_DEFINITIONS "BDEM_METIS_IDXTYPEWIDTH=${METIS_IDXTYPEWIDTH};BDEM_METIS_REALTYPEWIDTH=${METIS_REALTYPEWIDTH}")
endif()
mark_as_advanced(METIS_INCLUDE_DIR METIS_LIBRARY)
