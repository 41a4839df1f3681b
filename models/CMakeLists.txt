# startle_models: the learned models (sound, motion, detector): inference, training, evaluation.
file(GLOB_RECURSE STARTLE_MODELS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(startle_models STATIC ${STARTLE_MODELS_SOURCES})
target_link_libraries(startle_models PUBLIC startle_core)
startle_precompile(startle_models)
