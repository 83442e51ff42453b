# libtwintex: one library, one folder per pipeline stage.
file(GLOB TWINTEX_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/core/*.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/io/*.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/scene/*.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/planes/*.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/views/*.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/lines/*.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/stitch/*.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/optimize/*.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/inpaint/*.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/atlas/*.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/render/*.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/eval/*.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/synth/*.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/tiles/*.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/pipeline/*.cc)
# The libtorch side of MMRP is a module of its own, opened on demand (inpaint/mmrp_model.cc).
list(FILTER TWINTEX_SOURCES EXCLUDE REGEX "/inpaint/torch_eps_model\\.cc$")
add_library(twintex STATIC ${TWINTEX_SOURCES})
target_include_directories(twintex PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_include_directories(twintex PRIVATE /usr/include/stb)
target_link_libraries(twintex
  PUBLIC Eigen3::Eigen ${OpenCV_LIBS} TBB::tbb nlohmann_json::nlohmann_json spdlog::spdlog fmt::fmt
  PRIVATE CGAL::CGAL TinyGLTF::TinyGLTF embree yaml-cpp pugixml::pugixml PROJ::proj ZLIB::ZLIB OpenSSL::Crypto
          ${MAXFLOW_LIBRARY})
target_compile_definitions(twintex PRIVATE TWINTEX_VERSION="${PROJECT_VERSION}")
if(MPI_CXX_FOUND)
  target_link_libraries(twintex PRIVATE MPI::MPI_CXX)
  target_compile_definitions(twintex PUBLIC TWINTEX_HAVE_MPI)
  message(STATUS "twintex: MPI plane queue on (${MPI_CXX_LIBRARY_VERSION_STRING})")
endif()
target_include_directories(twintex PRIVATE ${MAXFLOW_INCLUDE_DIR})
# The shipped MMRP model (models/), the default of inpaint.mmrp_model.
target_compile_definitions(twintex PRIVATE TWINTEX_MODEL_DIR="${PROJECT_SOURCE_DIR}/models")
# MMRP's denoiser runs in libtwintex_torch.so, which libtwintex dlopens when a model is first
# asked for: linked into every executable, libtorch cost each command 0.5 s and 170 MB at start.
target_link_libraries(twintex PRIVATE ${CMAKE_DL_LIBS})
if(TORCH_FOUND)
  add_library(twintex_torch MODULE ${CMAKE_CURRENT_SOURCE_DIR}/inpaint/torch_eps_model.cc)
  set_target_properties(twintex_torch PROPERTIES
    LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib
    CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
  target_include_directories(twintex_torch PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(twintex_torch PRIVATE ${TORCH_LIBRARIES} nlohmann_json::nlohmann_json
                        ${OpenCV_LIBS})
  add_dependencies(twintex twintex_torch)
  target_compile_definitions(twintex PRIVATE TWINTEX_HAVE_TORCH
    TWINTEX_TORCH_MODULE_NAME="$<TARGET_FILE_NAME:twintex_torch>"
    TWINTEX_TORCH_MODULE_BUILT="$<TARGET_FILE:twintex_torch>")
  message(STATUS "twintex: MMRP inpainting on (libtorch ${Torch_VERSION}, loaded on demand)")
else()
  message(STATUS "twintex: MMRP inpainting off (no libtorch)")
endif()
