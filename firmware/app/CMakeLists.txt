# The application layer: the list of modules above the core that every firmware image starts.
add_library(fw_app STATIC fw_app.c)
target_include_directories(fw_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(fw_app PUBLIC fw_core)
set_target_properties(fw_app PROPERTIES POSITION_INDEPENDENT_CODE ON)
