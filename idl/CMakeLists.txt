# The wire contract: IDL under coteach/msg, C++ generated at build time by fastddsgen (never
# committed). One custom command for all IDLs: generating an IDL also regenerates every IDL it
# includes, so separate commands per file would write the same outputs (Ninja rejects that).
find_package(fastcdr REQUIRED)
find_package(fastrtps 2.9 REQUIRED)
find_program(FASTDDSGEN fastddsgen REQUIRED)

set(idl_names Common RobotState TaskConfig PolicyModel Instruction Status Segments Dataset)
set(gen_root ${CMAKE_CURRENT_BINARY_DIR}/generated)
set(gen_dir ${gen_root}/coteach/msg)
set(idl_files)
set(gen_sources)
set(gen_headers)
foreach(name IN LISTS idl_names)
  list(APPEND idl_files ${CMAKE_CURRENT_SOURCE_DIR}/coteach/msg/${name}.idl)
  list(APPEND gen_sources ${gen_dir}/${name}.cxx ${gen_dir}/${name}PubSubTypes.cxx)
  list(APPEND gen_headers ${gen_dir}/${name}.h ${gen_dir}/${name}PubSubTypes.h)
endforeach()

# -cs: case-sensitive names; -replace: overwrite stale output; -typeros2: register the types as
# coteach::msg::dds_::X_ so ROS 2 tools and other DDS vendors see ROS-conformant names.
add_custom_command(
  OUTPUT ${gen_sources} ${gen_headers}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${gen_dir}
  COMMAND ${FASTDDSGEN} -cs -replace -typeros2 -d ${gen_dir} -I ${CMAKE_CURRENT_SOURCE_DIR}
          ${idl_files}
  DEPENDS ${idl_files}
  WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
  COMMENT "Generating C++ from coteach/msg IDL"
  VERBATIM)

add_library(coteach_msgs STATIC ${gen_sources})
# Generated code is not ours to keep warning-free.
set_source_files_properties(${gen_sources} PROPERTIES COMPILE_OPTIONS "-w")
target_include_directories(coteach_msgs SYSTEM PUBLIC ${gen_root})
target_link_libraries(coteach_msgs PUBLIC fastrtps fastcdr)
