file(GLOB TWINTEX_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
# The program (twintex-core) and the command users run (twintex: launcher/launcher.cc sets
# glibc's huge-page tunable and executes twintex-core without loading its libraries first).
add_executable(twintex_core ${TWINTEX_APP_SOURCES})
set_target_properties(twintex_core PROPERTIES OUTPUT_NAME twintex-core)
target_link_libraries(twintex_core PRIVATE twintex CLI11::CLI11 yaml-cpp)
add_executable(twintex_cli ${CMAKE_CURRENT_SOURCE_DIR}/launcher/launcher.cc)
set_target_properties(twintex_cli PROPERTIES OUTPUT_NAME twintex)
add_dependencies(twintex_cli twintex_core)
# twintex view's web server (Debian's libcpp-httplib-dev).
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
target_link_libraries(twintex_core PRIVATE PkgConfig::HTTPLIB)
