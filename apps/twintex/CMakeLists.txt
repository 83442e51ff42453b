file(GLOB TWINTEX_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_executable(twintex_cli ${TWINTEX_APP_SOURCES})
set_target_properties(twintex_cli PROPERTIES OUTPUT_NAME twintex)
target_link_libraries(twintex_cli PRIVATE twintex CLI11::CLI11 yaml-cpp)
# twintex view's web server (Debian's libcpp-httplib-dev).
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
target_link_libraries(twintex_cli PRIVATE PkgConfig::HTTPLIB)
