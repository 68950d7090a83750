# cmake -DIN=pamctl_msgs.idl -DOUT=pamctl_msgs_dds_.idl -P ros2_idl.cmake
#
# Writes the installed IDL the way ROS 2 names the same messages on the wire: a ROS 2 package
# pamctl_msgs with msg/SensorSample.msg gets, from rosidl_generator_dds_idl, the struct
# SensorSample_ in module pamctl_msgs::msg::dds_, i.e. the DDS type name
# pamctl_msgs::msg::dds_::SensorSample_ (what `--ros2` registers). Only names change: fields,
# their order and types are the installed file's. Fails loudly if the IDL's shape changed so
# that the rewrite no longer applies.
file(READ "${IN}" idl)

string(REGEX MATCHALL "module msg {" opens "${idl}")
string(REGEX MATCHALL "// module msg\n" closes "${idl}")  # (a match with ";" would split)
string(REGEX MATCHALL "struct [A-Za-z0-9_]+ {" structs "${idl}")
list(LENGTH opens n_open)
list(LENGTH closes n_close)
list(LENGTH structs n_structs)
if(NOT n_open EQUAL 1 OR NOT n_close EQUAL 1 OR n_structs LESS 1)
  message(FATAL_ERROR "${IN}: expected one 'module msg {', one '};  // module msg' and "
                      "structs in it; found ${n_open}, ${n_close} and ${n_structs}")
endif()

string(REPLACE "module msg {" "module msg {\nmodule dds_ {" idl "${idl}")
string(REGEX REPLACE "};[ ]*// module msg" "};  // module dds_\n};  // module msg" idl "${idl}")
string(REGEX REPLACE "struct ([A-Za-z0-9_]+) {" "struct \\1_ {" idl "${idl}")

file(WRITE "${OUT}" "// Generated from ${IN} by ros2_idl.cmake: ROS 2 type names.\n${idl}")
