# simulation_interfaces built in the workspace only where no installed simulation_interfaces is
# found on the prefix path (tools/build_ws.sh decides). The definitions are upstream's,
# unchanged (see NOTICE), so the type hashes equal those of the system package.
cmake_minimum_required(VERSION 3.8)
project(simulation_interfaces)

find_package(ament_cmake REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(action_msgs REQUIRED)

file(GLOB msg_files RELATIVE "${CMAKE_CURRENT_SOURCE_DIR}" "msg/*.msg")
file(GLOB srv_files RELATIVE "${CMAKE_CURRENT_SOURCE_DIR}" "srv/*.srv")
file(GLOB action_files RELATIVE "${CMAKE_CURRENT_SOURCE_DIR}" "action/*.action")
list(SORT msg_files)
list(SORT srv_files)
list(SORT action_files)

rosidl_generate_interfaces(${PROJECT_NAME}
  ${msg_files}
  ${srv_files}
  ${action_files}
  DEPENDENCIES builtin_interfaces std_msgs geometry_msgs action_msgs
)

install(FILES LICENSE NOTICE DESTINATION share/${PROJECT_NAME})
ament_export_dependencies(rosidl_default_runtime)
ament_package()
