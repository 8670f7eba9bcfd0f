# The application layer: the list of modules above the core that every firmware image starts.
add_library(fw_app STATIC fw_app.c)
target_include_directories(fw_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(fw_app PUBLIC fw_core fw_robot)
# Motion generation (firmware/motion): its library and the adapter to the robot layer.
add_subdirectory(${CMAKE_CURRENT_SOURCE_DIR}/../motion ${CMAKE_CURRENT_BINARY_DIR}/../motion)
target_link_libraries(fw_app PUBLIC fw_motion_io fw_motion)
